//! The discrete supports under the rail: pad, or pad–sleeper–ballast layers, and their
//! complex dynamic stiffness at a frequency.

use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive, InvalidInput};
use crate::C64;

/// The support under the rail at each sleeper (MODEL.md §1): pad spring and dashpot to rigid
/// ground, optionally a second layer (sleeper/block mass on a ballast or slab layer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Support {
    /// Pad (fastener) stiffness `K_p`, N/m, > 0. Default 5e7 (paper Table 1).
    pub pad_stiffness_n_per_m: f64,
    /// Pad damping `C_p`, N·s/m, ≥ 0. Default 7.5e4 (paper Table 1). Not used when the layer
    /// gives `pad_loss_factor`.
    pub pad_damping_n_s_per_m: f64,
    /// Optional second layer under the pad. Default none (ballastless, paper §2).
    pub layer: Option<SupportLayer>,
}

/// Sleeper (or block) mass on a layer of stiffness `K_b` and damping `C_b` (MODEL.md §1), and
/// how the damping of the two-layer support is modelled.
///
/// Damping of each spring is a viscous dashpot (default: `k = K + iωC`, MODEL.md §1) or, when
/// its loss factor is given, hysteretic: `k = K(1 + iη)`, which then **replaces** the dashpot
/// (the `C` value is not used). The loss factors live here because they describe the
/// two-layer support; a single-pad support keeps the paper's dashpot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportLayer {
    /// Mass of the sleeper share under this rail `M_s`, kg, > 0 (half a monoblock sleeper).
    pub sleeper_mass_kg: f64,
    /// Layer stiffness `K_b` under this rail's share, N/m, > 0.
    pub stiffness_n_per_m: f64,
    /// Layer damping `C_b`, N·s/m, ≥ 0. Not used when `loss_factor` is given; a study gives
    /// exactly one of the two (`study::spec` refuses both, and neither).
    #[serde(default)]
    pub damping_n_s_per_m: f64,
    /// Pad loss factor `η_p`, [0, 4]: `k_p = K_p(1 + iη_p)` instead of `K_p + iωC_p`.
    /// Default none (the dashpot `support.pad_damping_n_s_per_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pad_loss_factor: Option<f64>,
    /// Layer loss factor `η_b`, [0, 4]: `k_b = K_b(1 + iη_b)` instead of `K_b + iωC_b`.
    /// Default none (the dashpot `damping_n_s_per_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
}

impl Default for Support {
    fn default() -> Self {
        Self {
            pad_stiffness_n_per_m: 5e7,
            pad_damping_n_s_per_m: 7.5e4,
            layer: None,
        }
    }
}

/// `K(1 + iη)` with a loss factor, else `K + iωC`.
fn spring(k: f64, c: f64, eta: Option<f64>, omega: f64) -> C64 {
    match eta {
        Some(eta) => C64::new(k, k * eta),
        None => C64::new(k, omega * c),
    }
}

impl Support {
    /// Dynamic stiffness the rail sees at a sleeper, N/m, at angular frequency `ω` rad/s:
    /// `k_p = K_p + iωC_p` (or `K_p(1 + iη_p)`), or with a layer
    /// `k_s = k_p(k_b − ω²M_s)/(k_p + k_b − ω²M_s)`, `k_b = K_b + iωC_b` (or `K_b(1 + iη_b)`):
    /// the pad in series with the sleeper mass on its layer (MODEL.md §1).
    pub fn dynamic_stiffness(&self, omega: f64) -> C64 {
        match &self.layer {
            None => C64::new(
                self.pad_stiffness_n_per_m,
                omega * self.pad_damping_n_s_per_m,
            ),
            Some(l) => {
                let (kp, kb) = self.layer_springs(l, omega);
                kp * kb / (kp + kb)
            }
        }
    }

    /// Sleeper displacement per unit rail displacement at the rail seat, at `ω` rad/s:
    /// `u_s/u_r = k_p/(k_p + k_b − ω²M_s)` (the pad in series with the sleeper mass on its
    /// layer, MODEL.md §1), dimensionless; `None` without a sleeper layer.
    pub fn sleeper_transmissibility(&self, omega: f64) -> Option<C64> {
        let l = self.layer.as_ref()?;
        let (kp, kb) = self.layer_springs(l, omega);
        Some(kp / (kp + kb))
    }

    /// On the two-layer support `l`, at `ω` rad/s: the pad `k_p` and the sleeper mass on its
    /// layer `k_b − ω²M_s`, N/m (MODEL.md §1).
    fn layer_springs(&self, l: &SupportLayer, omega: f64) -> (C64, C64) {
        let kp = spring(
            self.pad_stiffness_n_per_m,
            self.pad_damping_n_s_per_m,
            l.pad_loss_factor,
            omega,
        );
        let kb = spring(
            l.stiffness_n_per_m,
            l.damping_n_s_per_m,
            l.loss_factor,
            omega,
        ) - omega * omega * l.sleeper_mass_kg;
        (kp, kb)
    }

    pub fn validate(&self) -> Result<(), InvalidInput> {
        positive("support.pad_stiffness_n_per_m", self.pad_stiffness_n_per_m)?;
        non_negative("support.pad_damping_n_s_per_m", self.pad_damping_n_s_per_m)?;
        if let Some(l) = &self.layer {
            positive("support.layer.sleeper_mass_kg", l.sleeper_mass_kg)?;
            positive("support.layer.stiffness_n_per_m", l.stiffness_n_per_m)?;
            non_negative("support.layer.damping_n_s_per_m", l.damping_n_s_per_m)?;
            for (field, eta) in [
                ("support.layer.pad_loss_factor", l.pad_loss_factor),
                ("support.layer.loss_factor", l.loss_factor),
            ] {
                if let Some(eta) = eta {
                    if !(0.0..=4.0).contains(&eta) {
                        return Err(InvalidInput::new(field, "must be in [0, 4]", eta));
                    }
                }
            }
        }
        Ok(())
    }
}

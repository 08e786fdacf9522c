//! Model parameters: plain serde data whose defaults are the paper's Table 1 and the
//! conventions of `shared/MODEL.md`. Every field states its unit, its valid range, its default
//! and the source of the default. `validate()` checks every rule and names the field.
//!
//! A study file (TOML) deserialises into [`Model`] with `deny_unknown_fields`; omitted fields
//! keep their defaults.

mod layout;
mod rail;
mod support;
mod vehicle;

pub use layout::{Layout, Perturbation, Tolerance};
pub use rail::{BeamTheory, Ends, Rail, RailPreset, RAIL_POISSON_RATIO};
pub use support::{Support, SupportLayer};
pub use vehicle::{LoadCase, Vehicle, VehicleSpec};

use serde::{Deserialize, Serialize};

use crate::error::{non_negative, positive, InvalidInput};
use crate::physics::contact_filter::ContactFilter;
use crate::physics::spectra::Spectrum;

/// Whether a name is 1–64 letters, digits, `-` or `_`: it names files (figures per load
/// case), CSV cells and Markdown table cells, so a separator, a comma, a quote or a line break
/// would break them.
pub fn plain_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// Load cases: at least one; names plain ([`plain_name`]) and unique (case-insensitive);
/// payloads finite and ≥ 0. `field` names the list (`loads`, `vehicles[0].loads`).
pub fn check_loads(field: &str, loads: &[LoadCase]) -> Result<(), InvalidInput> {
    if loads.is_empty() {
        return Err(InvalidInput::new(
            field,
            "must hold at least one load case",
            "[]",
        ));
    }
    for (i, l) in loads.iter().enumerate() {
        if l.name.trim().is_empty() {
            return Err(InvalidInput::new(
                format!("{field}[{i}].name"),
                "must not be empty",
                "''",
            ));
        }
        if !plain_name(&l.name) {
            return Err(InvalidInput::new(
                format!("{field}[{i}].name"),
                "must be 1–64 letters, digits, '-' or '_' (it names figure files and table \
                 cells)",
                format!("'{}'", l.name),
            ));
        }
        non_negative(&format!("{field}[{i}].payload_kg"), l.payload_kg)?;
        if loads[..i]
            .iter()
            .any(|o| o.name.eq_ignore_ascii_case(&l.name))
        {
            return Err(InvalidInput::new(
                format!("{field}[{i}].name"),
                "must be unique",
                format!("'{}'", l.name),
            ));
        }
    }
    Ok(())
}

/// Linearised Hertz wheel–rail contact (MODEL.md §3, paper eq. 4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Contact {
    /// Wheel radius `R`, m, > 0. Default 0.42 (MODEL.md §3).
    pub wheel_radius_m: f64,
    /// Hertz constant `G`, m/N^{2/3}, > 0. Default none: `4.57·R^{−0.149}·1e-8` (new conical
    /// tread, MODEL.md §3).
    pub hertz_constant: Option<f64>,
    /// Contact stiffness `K_H` given directly, N/m, > 0, for every load case. Default none:
    /// computed from the wheel load.
    pub stiffness_n_per_m: Option<f64>,
    /// The contact filter on the irregularity spectrum (MODEL.md §10,
    /// [`crate::physics::contact_filter`]): `"none"` (default, the paper's point contact) or
    /// `"isotropic_disc"`.
    #[serde(skip_serializing_if = "ContactFilter::is_none")]
    pub filter: ContactFilter,
    /// Crown radius of the rail head `R_r`, m, > 0, which with the wheel radius sets the
    /// contact patch of the filter. Default none: 0.30 m (the R300 crown of the 60 kg/m rail,
    /// [`crate::physics::contact_filter::RAIL_HEAD_RADIUS_M`]). Refused without a filter.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rail_head_radius_m: Option<f64>,
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            wheel_radius_m: 0.42,
            hertz_constant: None,
            stiffness_n_per_m: None,
            filter: ContactFilter::None,
            rail_head_radius_m: None,
        }
    }
}

impl Contact {
    pub fn validate(&self) -> Result<(), InvalidInput> {
        positive("contact.wheel_radius_m", self.wheel_radius_m)?;
        if let Some(g) = self.hertz_constant {
            positive("contact.hertz_constant", g)?;
        }
        if let Some(k) = self.stiffness_n_per_m {
            positive("contact.stiffness_n_per_m", k)?;
        }
        if let Some(r) = self.rail_head_radius_m {
            positive("contact.rail_head_radius_m", r)?;
            if self.filter.is_none() {
                return Err(InvalidInput::new(
                    "contact.rail_head_radius_m",
                    "sets only the contact filter's patch; give contact.filter too, or leave \
                     the key out",
                    r,
                ));
            }
        }
        Ok(())
    }
}

/// Where the vehicle stands and where the rail response is observed (MODEL.md §5).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Setup {
    /// Observation point `x_o`, m, in (0, L). Default none: the rail midpoint `L/2`.
    pub observation_x_m: Option<f64>,
    /// Carbody centre `x_v`, m; all wheelsets must stand inside (0, L). Default none: `L/2`.
    pub vehicle_x_m: Option<f64>,
}

/// The whole model: track, vehicle, contact, excitation and setup. Defaults: the paper.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Model {
    pub rail: Rail,
    pub support: Support,
    pub layout: Layout,
    pub vehicle: Vehicle,
    /// Load cases; default AW0–AW3 (MODEL.md §2). A study's list replaces the default list.
    pub loads: LoadCases,
    pub contact: Contact,
    /// Input irregularity spectrum. Default Sato `A = 4.15e-8` (MODEL.md §4).
    pub irregularity: Spectrum,
    /// Wheel roughness (`[model.wheel_roughness]`, MODEL.md §10,
    /// [`crate::physics::spectra::wheel`]): one-sided spatial PSD of each wheel's own
    /// roughness, in any form of [`Spectrum`] (a `table`, `third_octave` levels, …), the same
    /// on every wheel but uncorrelated between the wheels and with the rail's. Default none:
    /// no wheel roughness (the paper's input; every result as without the key). No default
    /// table is built in: a study gives its measured wheels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wheel_roughness: Option<Spectrum>,
    pub setup: Setup,
    /// Named cars for a fleet envelope (`[[model.vehicles]]`, [`crate::physics::fleet`]):
    /// presets or given in full. Default none: the envelope covers `vehicle` alone.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub vehicles: Vec<VehicleSpec>,
}

/// A list of load cases, defaulting to AW0–AW3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct LoadCases(pub Vec<LoadCase>);

impl Default for LoadCases {
    fn default() -> Self {
        Self(LoadCase::defaults())
    }
}

impl Model {
    /// Observation point, m (default `L/2`).
    pub fn observation_x(&self) -> f64 {
        self.setup
            .observation_x_m
            .unwrap_or(self.layout.length_m / 2.0)
    }

    /// The track must dissipate: with every damping zero (pad dashpot or loss factor, layer
    /// dashpot or loss factor, rail loss factor) its resonances are undamped, a PSD peak is
    /// as large as the grid happens to come near it (1.6e-9 to 2e4 m²/Hz were seen) and a
    /// ranking changes with the grid. The frequency-domain objective refuses such a model.
    pub fn require_damping(&self) -> Result<(), InvalidInput> {
        let s = &self.support;
        let pad = match s.layer.as_ref().and_then(|l| l.pad_loss_factor) {
            Some(eta) => eta > 0.0,
            None => s.pad_damping_n_s_per_m > 0.0,
        };
        let layer = s.layer.as_ref().is_some_and(|l| match l.loss_factor {
            Some(eta) => eta > 0.0,
            None => l.damping_n_s_per_m > 0.0,
        });
        if pad || layer || self.rail.loss_factor > 0.0 {
            return Ok(());
        }
        Err(InvalidInput::new(
            "support.pad_damping_n_s_per_m",
            "the track has no damping at all (pad and layer dashpots and loss factors, \
             rail.loss_factor: all zero), so its resonance peaks are unbounded and depend on \
             the frequency grid; give a pad dashpot, a loss factor or a rail loss factor",
            s.pad_damping_n_s_per_m,
        ))
    }

    /// Carbody centre, m (default `L/2`).
    pub fn vehicle_x(&self) -> f64 {
        self.setup.vehicle_x_m.unwrap_or(self.layout.length_m / 2.0)
    }

    /// Look a load case up by name (case-insensitive).
    pub fn load(&self, name: &str) -> Result<&LoadCase, InvalidInput> {
        self.loads
            .0
            .iter()
            .find(|l| l.name.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                let names: Vec<&str> = self.loads.0.iter().map(|l| l.name.as_str()).collect();
                InvalidInput::new(
                    "load",
                    format!("must be one of {}", names.join(", ")),
                    format!("'{name}'"),
                )
            })
    }

    /// Check every rule; the error names the field.
    pub fn validate(&self) -> Result<(), crate::error::Error> {
        self.rail.validate()?;
        self.support.validate()?;
        self.layout.validate()?;
        self.vehicle.validate()?;
        self.contact.validate()?;
        check_loads("loads", &self.loads.0)?;
        self.irregularity.validate("irregularity")?;
        if let Some(w) = &self.wheel_roughness {
            w.validate("wheel_roughness")?;
        }
        let (lb, lw) = (
            self.vehicle.bogie_half_distance_m,
            self.vehicle.wheelbase_half_m,
        );
        let span = 2.0 * (lb + lw);
        if span >= self.layout.length_m {
            return Err(InvalidInput::new(
                "layout.length_m",
                format!(
                    "the rail must be longer than the vehicle's wheelset span \
                     2(vehicle.bogie_half_distance_m + vehicle.wheelbase_half_m) = 2({lb} + {lw}) = {span} m"
                ),
                self.layout.length_m,
            )
            .into());
        }
        self.validate_geometry(self.observation_x(), self.vehicle_x())?;
        Ok(())
    }

    /// Check that an observation point and a vehicle position fit on the rail.
    pub fn validate_geometry(&self, x_o: f64, x_v: f64) -> Result<(), InvalidInput> {
        let l = self.layout.length_m;
        if !(x_o.is_finite() && x_o > 0.0 && x_o < l) {
            return Err(InvalidInput::new(
                "setup.observation_x_m",
                format!("must lie inside the rail (0, {l}) m"),
                x_o,
            ));
        }
        let offs = self.vehicle.wheelset_offsets();
        let (front, rear) = (x_v + offs[0], x_v + offs[3]);
        if !(x_v.is_finite() && rear > 0.0 && front < l) {
            return Err(InvalidInput::new(
                "setup.vehicle_x_m",
                format!(
                    "every wheelset must stand inside the rail (0, {l}) m (with the car centred here they span {rear}..{front} m)"
                ),
                x_v,
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests;

//! The structural check of one design (MODEL.md §11): the static rail seat load, base
//! (ballast) pressure, rail bending stress and rail deflection of the car standing on the
//! track ([`crate::physics::statics`]), their design values by Eisenmann's dynamic factor,
//! and the utilisation of the limits a study gives.
//!
//! The car stands at the envelope's positions (the offsets of
//! [`crate::design::objective::PositionLayout::for_model`], by default the one position at
//! the model's vehicle position); each quantity is its maximum over the positions, and over
//! the sleepers or along the rail, with where it sits. Everything is linear in the wheel load,
//! so one static solve per position serves every load case.

use std::sync::{Arc, Mutex, MutexGuard};

use serde::{Deserialize, Serialize};

use crate::design::objective::{Envelope, PositionLayout};
use crate::error::{InvalidInput, Result};
use crate::physics::model::Model;
use crate::physics::statics::{solve_model, StaticSolution};

/// Eisenmann's speed factor `η(V)`: 1 up to 60 km/h, `1 + (V − 60)/140` above (to 200 km/h).
pub fn eisenmann_eta(speed_kmh: f64) -> f64 {
    if speed_kmh <= 60.0 {
        1.0
    } else {
        1.0 + (speed_kmh - 60.0) / 140.0
    }
}

/// Eisenmann's dynamic factor `1 + t·δ·η(V)` (MODEL.md §11): `t` the probability multiplier,
/// `δ` the track condition.
pub fn eisenmann_factor(speed_kmh: f64, track_condition: f64, probability_factor: f64) -> f64 {
    1.0 + probability_factor * track_condition * eisenmann_eta(speed_kmh)
}

/// Highest speed Eisenmann's `η(V)` is stated for, km/h.
pub const EISENMANN_MAX_SPEED_KMH: f64 = 200.0;

/// Limits on the design values (`[structure.limits]`); none by default (they are site- and
/// standard-specific, MODEL.md §11).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StructureLimits {
    /// Largest design rail seat load, N.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rail_seat_load_n: Option<f64>,
    /// Largest design base (ballast) pressure, Pa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ballast_pressure_pa: Option<f64>,
    /// Largest design rail bending stress, Pa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rail_bending_stress_pa: Option<f64>,
    /// Largest design rail deflection, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rail_deflection_m: Option<f64>,
}

impl StructureLimits {
    /// Whether any limit is given.
    pub fn any(&self) -> bool {
        self.rail_seat_load_n.is_some()
            || self.ballast_pressure_pa.is_some()
            || self.rail_bending_stress_pa.is_some()
            || self.rail_deflection_m.is_some()
    }
}

/// The `[structure]` study keys (MODEL.md §11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StructureSettings {
    /// The whole sleeper's bearing area `A_b`, m², > 0. Default 0.57: the upper-bound
    /// pressure distribution of concrete-sleeper design (the seat load spread over the
    /// length `l − g` beneath each rail seat, `l` the sleeper length, `g` the distance of the
    /// rail seats), `2·b·(l − g)` = 2 × 0.26 m × (2.6 − 1.5) m = 0.572 m² for a 2.6 m
    /// monoblock sleeper of 0.26 m mean base width (a metro sleeper of China's type III
    /// length). Give the sleeper's own.
    pub sleeper_bearing_area_m2: f64,
    /// The rail's section modulus `W` at the foot, m³, > 0, for the bending stress
    /// `max|M|/W`. Default 3.96e-4: the 60 kg/m rail of the model's `I = 3.217e-5 m⁴`
    /// (CHN60, GB 2585: `I_x` = 3217 cm⁴, foot modulus 396 cm³).
    pub rail_section_modulus_m3: f64,
    /// Eisenmann's track condition `δ`: 0.1 very good, 0.2 good, 0.3 poor. Default 0.2.
    pub track_condition: f64,
    /// Eisenmann's probability multiplier `t`: 1, 2 or 3 for 68 %, 95 % or 99.7 % of the
    /// dynamic loads below the design value. Default 3.
    pub probability_factor: f64,
    /// The limits (none by default).
    pub limits: StructureLimits,
}

impl Default for StructureSettings {
    fn default() -> Self {
        Self {
            sleeper_bearing_area_m2: 0.57,
            rail_section_modulus_m3: 3.96e-4,
            track_condition: 0.2,
            probability_factor: 3.0,
            limits: StructureLimits::default(),
        }
    }
}

impl StructureSettings {
    /// The settings of a `[structure]` TOML table (unknown keys refused).
    pub fn deserialize_from(t: &toml::Table) -> std::result::Result<Self, String> {
        Self::deserialize(t.clone()).map_err(|e| e.message().trim().to_string())
    }

    /// Check every rule; `prefix` names the table (`structure.`).
    pub fn validate(&self, prefix: &str) -> std::result::Result<(), InvalidInput> {
        crate::error::positive(
            &format!("{prefix}sleeper_bearing_area_m2"),
            self.sleeper_bearing_area_m2,
        )?;
        crate::error::positive(
            &format!("{prefix}rail_section_modulus_m3"),
            self.rail_section_modulus_m3,
        )?;
        if !(self.track_condition > 0.0 && self.track_condition <= 1.0) {
            return Err(InvalidInput::new(
                format!("{prefix}track_condition"),
                "must be in (0, 1] (Eisenmann's δ: 0.1 very good, 0.2 good, 0.3 poor track)",
                self.track_condition,
            ));
        }
        if !(self.probability_factor >= 1.0 && self.probability_factor <= 3.0) {
            return Err(InvalidInput::new(
                format!("{prefix}probability_factor"),
                "must be in [1, 3] (Eisenmann's t: 1, 2 or 3 for 68 %, 95 % or 99.7 %)",
                self.probability_factor,
            ));
        }
        let l = &self.limits;
        for (key, v) in [
            ("rail_seat_load_n", l.rail_seat_load_n),
            ("ballast_pressure_pa", l.ballast_pressure_pa),
            ("rail_bending_stress_pa", l.rail_bending_stress_pa),
            ("rail_deflection_m", l.rail_deflection_m),
        ] {
            if let Some(v) = v {
                crate::error::positive(&format!("{prefix}limits.{key}"), v)?;
            }
        }
        Ok(())
    }
}

/// The four checked quantities, in the order of the CSV rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    RailSeatLoad,
    BallastPressure,
    RailBendingStress,
    RailDeflection,
}

impl Quantity {
    pub const ALL: [Quantity; 4] = [
        Quantity::RailSeatLoad,
        Quantity::BallastPressure,
        Quantity::RailBendingStress,
        Quantity::RailDeflection,
    ];

    /// The CSV name.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::RailSeatLoad => "rail_seat_load",
            Quantity::BallastPressure => "ballast_pressure",
            Quantity::RailBendingStress => "rail_bending_stress",
            Quantity::RailDeflection => "rail_deflection",
        }
    }

    /// Words for a sentence.
    pub fn words(self) -> &'static str {
        match self {
            Quantity::RailSeatLoad => "rail seat load",
            Quantity::BallastPressure => "ballast pressure",
            Quantity::RailBendingStress => "rail bending stress",
            Quantity::RailDeflection => "rail deflection",
        }
    }

    /// SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::RailSeatLoad => "N",
            Quantity::BallastPressure | Quantity::RailBendingStress => "Pa",
            Quantity::RailDeflection => "m",
        }
    }

    /// The limit of this quantity, if given.
    pub fn limit(self, l: &StructureLimits) -> Option<f64> {
        match self {
            Quantity::RailSeatLoad => l.rail_seat_load_n,
            Quantity::BallastPressure => l.ballast_pressure_pa,
            Quantity::RailBendingStress => l.rail_bending_stress_pa,
            Quantity::RailDeflection => l.rail_deflection_m,
        }
    }

    /// A value in engineering units for a sentence: kN, kPa, MPa, mm.
    pub fn pretty(self, v: f64) -> String {
        match self {
            Quantity::RailSeatLoad => format!("{:.1} kN", v / 1e3),
            Quantity::BallastPressure => format!("{:.0} kPa", v / 1e3),
            Quantity::RailBendingStress => format!("{:.1} MPa", v / 1e6),
            Quantity::RailDeflection => format!("{:.2} mm", v * 1e3),
        }
    }
}

/// One checked quantity of one design under one load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureRow {
    pub quantity: Quantity,
    /// The static value (positive magnitude), in the quantity's unit.
    pub static_value: f64,
    /// The design value: static × Eisenmann's factor.
    pub design_value: f64,
    pub limit: Option<f64>,
    /// `design / limit`, where a limit is given.
    pub utilisation: Option<f64>,
    /// Where the maximum sits, m along the rail (a sleeper, or a point of the rail).
    pub at_m: f64,
}

/// The structural check of one design under one load case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureCheck {
    pub sleepers: usize,
    pub load: String,
    /// The speed the design value is for, km/h, and Eisenmann's factor there.
    pub speed_kmh: f64,
    pub dynamic_factor: f64,
    pub rows: Vec<StructureRow>,
}

impl StructureCheck {
    /// The row of a quantity.
    pub fn row(&self, q: Quantity) -> Option<&StructureRow> {
        self.rows.iter().find(|r| r.quantity == q)
    }

    /// The rows whose design value exceeds their limit.
    pub fn exceeded(&self) -> impl Iterator<Item = &StructureRow> {
        self.rows
            .iter()
            .filter(|r| r.utilisation.is_some_and(|u| u > 1.0))
    }

    /// The largest utilisation of any limit, if any limit is given.
    pub fn max_utilisation(&self) -> Option<f64> {
        self.rows
            .iter()
            .filter_map(|r| r.utilisation)
            .fold(None, |m, u| Some(m.map_or(u, |m: f64| m.max(u))))
    }
}

/// The maxima of one static solution: `(value, at)` per quantity in [`Quantity::ALL`] order.
fn maxima(sol: &StaticSolution, length_m: f64, s: &StructureSettings) -> [(f64, f64); 4] {
    let seat = sol.max_rail_seat_load();
    let w = sol.max_deflection();
    let m = sol.max_moment(length_m);
    [
        (seat.value, seat.at_m),
        (2.0 * seat.value / s.sleeper_bearing_area_m2, seat.at_m),
        (m.value / s.rail_section_modulus_m3, m.at_m),
        (w.value, w.at_m),
    ]
}

/// The structural check of `model` (its layout, supports, car and load cases) for the load
/// cases `loads`, the car at the envelope's positions, the design value at `speed_kmh`.
pub fn check(
    model: &Model,
    env: &Envelope,
    settings: &StructureSettings,
    loads: &[String],
    speed_kmh: f64,
) -> Result<Vec<StructureCheck>> {
    check_shared(model, env, settings, loads, speed_kmh, None)
}

/// The static solves that structural checks may share ([`check_shared`]): one per car
/// position and first load, kept with the design, the positions' layout and the load's name
/// (a check finds only the solves of its own design, positions and first load).
#[derive(Default)]
pub struct StaticSolves {
    solved: Mutex<Vec<Solved>>,
}

/// One entry of [`StaticSolves`]: the design, the positions, the first load, the solves.
type Solved = (Model, PositionLayout, String, Arc<Vec<StaticSolution>>);

impl StaticSolves {
    fn lock(&self) -> Result<MutexGuard<'_, Vec<Solved>>> {
        self.solved
            .lock()
            .map_err(|_| crate::error::Error::Failure {
                what: "structural check",
                detail: "a check sharing the static solves panicked".into(),
            })
    }

    /// The solves of `model` at `layout` under the load `first`, from the cache or computed
    /// (and kept).
    fn get_or_solve(
        &self,
        model: &Model,
        layout: PositionLayout,
        first: &str,
        solve: impl FnOnce() -> Result<Vec<StaticSolution>>,
    ) -> Result<Arc<Vec<StaticSolution>>> {
        let find = |v: &[Solved]| {
            v.iter()
                .find(|(m, l, f, _)| *l == layout && f == first && m == model)
                .map(|(_, _, _, s)| Arc::clone(s))
        };
        if let Some(s) = find(&self.lock()?) {
            return Ok(s);
        }
        // solved outside the lock (two checks may solve the same positions at once: the same
        // bits, the first kept)
        let s = Arc::new(solve()?);
        let mut v = self.lock()?;
        if let Some(kept) = find(&v) {
            return Ok(kept);
        }
        v.push((model.clone(), layout, first.to_string(), Arc::clone(&s)));
        Ok(s)
    }
}

/// [`check`], the static solves taken from `shared` where another check of the same design
/// made them (the same design, positions and first load: the same bits), or made here and
/// kept there.
pub fn check_shared(
    model: &Model,
    env: &Envelope,
    settings: &StructureSettings,
    loads: &[String],
    speed_kmh: f64,
    shared: Option<&StaticSolves>,
) -> Result<Vec<StructureCheck>> {
    settings.validate("structure.")?;
    if !(speed_kmh.is_finite() && speed_kmh > 0.0 && speed_kmh <= EISENMANN_MAX_SPEED_KMH) {
        return Err(InvalidInput::new(
            "speed",
            format!(
                "must be finite, > 0 and at most {EISENMANN_MAX_SPEED_KMH} km/h (Eisenmann's \
                 speed factor is stated up to there)"
            ),
            speed_kmh,
        )
        .into());
    }
    let layout = PositionLayout::for_model(model, env);
    let offsets = layout.offsets(model.layout.spacing());
    let x_v = model.vehicle_x();
    // one solve per position, for the first load; the others scale
    let first = loads.first().map(String::as_str).unwrap_or("AW0");
    let p0 = model.vehicle.wheel_load_n(model.load(first)?.payload_kg);
    let solve = || -> Result<Vec<StaticSolution>> {
        offsets
            .iter()
            .map(|off| solve_model(model, x_v + off, first))
            .collect()
    };
    let sols = match shared {
        Some(cache) => cache.get_or_solve(model, layout, first, solve)?,
        None => Arc::new(solve()?),
    };
    let phi = eisenmann_factor(
        speed_kmh,
        settings.track_condition,
        settings.probability_factor,
    );
    let length = model.layout.length_m;
    let mut out = Vec::with_capacity(loads.len());
    for name in loads {
        let p = model.vehicle.wheel_load_n(model.load(name)?.payload_kg);
        let f = p / p0;
        let mut best = [(0.0f64, 0.0f64); 4];
        for sol in sols.iter() {
            let scaled = sol.scaled(f);
            for (b, v) in best.iter_mut().zip(maxima(&scaled, length, settings)) {
                if v.0 > b.0 {
                    *b = v;
                }
            }
        }
        let rows = Quantity::ALL
            .iter()
            .zip(best)
            .map(|(&q, (v, at))| {
                let design = v * phi;
                let limit = q.limit(&settings.limits);
                StructureRow {
                    quantity: q,
                    static_value: v,
                    design_value: design,
                    limit,
                    utilisation: limit.map(|l| design / l),
                    at_m: at,
                }
            })
            .collect();
        out.push(StructureCheck {
            sleepers: model.layout.sleepers,
            load: name.clone(),
            speed_kmh,
            dynamic_factor: phi,
            rows,
        });
    }
    Ok(out)
}

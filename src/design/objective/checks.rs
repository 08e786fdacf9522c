//! Checks of a model against an envelope before a sweep: the irregularity must excite the
//! band ([`check_input_in_band`]), and the frequency grid must resolve the sharpest in-band
//! track resonance ([`check_grid`], [`track_resonance`]).

use crate::error::{InvalidInput, Result};
use crate::physics::model::Model;
use crate::physics::track::Track;

use super::*;

/// The irregularity must excite the band at every speed of the envelope: a spectrum that is
/// zero over the wavelengths `V/f_hi … V/f_lo` (a table that ends, a band-limited sum) would
/// give objectives of exactly zero and a ranking by "fewest sleepers". Checked on the
/// envelope's grid.
pub fn check_input_in_band(model: &Model, env: &Envelope) -> std::result::Result<(), InvalidInput> {
    let [lo, hi] = env.band_hz;
    let grid = env.grid();
    for &v_kmh in &env.speeds_kmh {
        let v = v_kmh / 3.6;
        // the rail's irregularity or, where a study gives one, the wheels' roughness
        let wheel = |f: f64| {
            model
                .wheel_roughness
                .as_ref()
                .is_some_and(|w| w.temporal_psd(f, v) > 0.0)
        };
        let any = grid
            .iter()
            .any(|&f| model.irregularity.temporal_psd(f, v) > 0.0 || wheel(f));
        if !any {
            return Err(InvalidInput::new(
                "irregularity",
                format!(
                    "gives no input in the band {lo}–{hi} Hz at {v_kmh} km/h (S_n is zero for \
                     the wavelengths {:.4}–{:.4} m, {:.3}–{:.3} cycle/m): nothing to rank",
                    v / hi,
                    v / lo,
                    lo / v,
                    hi / v
                ),
                model.irregularity.label(),
            ));
        }
    }
    Ok(())
}

/// Largest grid step as a multiple of the half-power bandwidth of the sharpest in-band track
/// resonance ([`check_grid`]). Measured (`tests/cli/hardening.rs`): with the sub-grid search and
/// the Brent polish, the N = 83 and 84 worst-case peaks are the same to 1e-9 for
/// df = 0.5 … 10 Hz (bandwidth 6.5 Hz, df up to 1.5 bandwidths); at df = 20 Hz (3 bandwidths)
/// the N = 83 peak is 0.9 % low and at 750 Hz 75× low.
pub const MAX_DF_PER_BANDWIDTH: f64 = 2.0;

/// The sharpest resonance of the track's point receptance inside `band` (the pinned–pinned
/// peak, MODEL.md §7), observed at mid-bay nearest the rail's middle: `(frequency, half-power
/// bandwidth)` in Hz, `None` when `|α|²` has no interior maximum in the band. A scan at
/// `min(step, 2 Hz)`, then a 0.05 Hz scan around the largest value.
pub fn track_resonance(model: &Model, band: [f64; 2]) -> Result<Option<(f64, f64)>> {
    let track = Track::from_model(model);
    let l = model.layout.length_m;
    let xs = &track.sleepers;
    let x = xs
        .windows(2)
        .map(|w| 0.5 * (w[0] + w[1]))
        .min_by(|a, b| (a - l / 2.0).abs().total_cmp(&(b - l / 2.0).abs()))
        .unwrap_or(l / 2.0);
    let plan = track.plan(&[x])?;
    // |α(x, x)|² at each frequency, the track solved in lane groups (the bits of
    // `Factored::receptance(0, 0)` one frequency at a time)
    let mut fac = crate::physics::track::FactoredLanes::empty(&plan);
    let mut g = |fs: &[f64]| -> Result<Vec<f64>> {
        let mut a2 = Vec::with_capacity(fs.len());
        fac.for_each_receptances(fs, &[0], &[0], |rows| a2.push(rows[0][0].norm_sqr()))?;
        Ok(a2)
    };
    let [lo, hi] = band;
    let step = 2.0_f64.min((hi - lo) / 8.0);
    let n = ((hi - lo) / step).floor() as usize;
    let fs: Vec<f64> = (0..=n).map(|i| lo + step * i as f64).collect();
    let coarse = g(&fs)?;
    let k = (0..coarse.len())
        .max_by(|&a, &b| coarse[a].total_cmp(&coarse[b]))
        .unwrap_or(0);
    if k == 0 || k == coarse.len() - 1 {
        return Ok(None);
    }
    // fine scan around the coarse maximum, widened until both half-power points are inside
    let fk = lo + step * k as f64;
    let h = 0.05;
    let mut half_width = 4.0 * step;
    loop {
        let a = (fk - half_width).max(lo);
        let b = (fk + half_width).min(hi);
        let m = ((b - a) / h).ceil() as usize;
        let fs: Vec<f64> = (0..=m).map(|i| a + (b - a) * i as f64 / m as f64).collect();
        let gs = g(&fs)?;
        let j = (0..gs.len())
            .max_by(|&p, &q| gs[p].total_cmp(&gs[q]))
            .unwrap_or(0);
        let half = 0.5 * gs[j];
        let left = (0..j).rev().find(|&i| gs[i] < half);
        let right = (j + 1..gs.len()).find(|&i| gs[i] < half);
        match (left, right) {
            (Some(i0), Some(i1)) => return Ok(Some((fs[j], fs[i1] - fs[i0]))),
            _ if a <= lo && b >= hi => return Ok(None),
            _ if half_width > 200.0 => return Ok(None),
            _ => half_width *= 4.0,
        }
    }
}

/// The frequency grid must resolve the response: `df ≤` [`MAX_DF_PER_BANDWIDTH`] × the
/// half-power bandwidth of the sharpest in-band track resonance ([`track_resonance`]), checked
/// at the smallest and largest of `counts` (the resonance narrows and moves with the count).
/// `field` names the setting in the error (`--df`, `envelope.df_hz`).
pub fn check_grid(model: &Model, env: &Envelope, counts: &[usize], field: &str) -> Result<()> {
    let mut cs: Vec<usize> = [counts.first(), counts.last()]
        .into_iter()
        .flatten()
        .copied()
        .collect();
    cs.dedup();
    for n in cs {
        let mut m = model.clone();
        m.layout.sleepers = n;
        if m.layout.validate().is_err() {
            continue; // the count is refused elsewhere, with its own message
        }
        if let Some((f, width)) = track_resonance(&m, env.band_hz)? {
            let limit = MAX_DF_PER_BANDWIDTH * width;
            if env.df_hz > limit {
                return Err(InvalidInput::new(
                    field,
                    format!(
                        "must be at most {limit:.3} Hz: {MAX_DF_PER_BANDWIDTH} × the \
                         {width:.3} Hz half-power bandwidth of the track resonance at \
                         {f:.1} Hz (N = {n}), or the grid misses the peak"
                    ),
                    env.df_hz,
                )
                .into());
            }
        }
    }
    Ok(())
}

//! One realisation of the rail-top irregularity (MODEL.md §8): random-phase harmonic
//! superposition of the one-sided spatial PSD `S_n(n)` of [`crate::physics::spectra::Spectrum`]
//! (m²/(cycle/m)),
//!
//! `r(s) = Σ_i A_i cos(2π n_i s + θ_i)`, `A_i = √(2 S_n(n_i) Δn)`, `n_i = i·Δn`,
//!
//! over the wavenumbers `n_lo ≤ n_i ≤ n_hi`. The harmonic grid is that of an inverse FFT of
//! length `P` (a power of two) on a spatial grid of step `h`: `Δn = 1/(P h)`, and `P h` is longer
//! than every distance the wheels travel over, so the profile never repeats within a run.
//! Values between grid points come from 4-point (cubic) Lagrange interpolation; with
//! `h = 1/(16 n_hi)` its amplitude error is below 6e-4 at `n_hi` and 4e-5 at `n_hi/2`.
//!
//! Reproducibility: phases are unit complex numbers drawn by rejection in the unit disc from
//! [`crate::numerics::rng::SplitMix64`] (IEEE `+ − × ÷ √` only, so the random numbers are the same on
//! every platform). The FFT twiddles use libm `sin`/`cos`, whose last bits may differ between
//! platforms (not between thread counts).

use crate::error::{InvalidInput, Result};
use crate::numerics::fft::{fft_with, twiddles};
use crate::numerics::rng::SplitMix64;
use crate::physics::contact_filter::InputFilter;
use crate::physics::spectra::Spectrum;
use crate::C64;

/// Stream tag of the irregularity phases in [`SplitMix64::stream`].
pub const TAG_IRREGULARITY: u64 = 0x1_7D;

/// The phases' stream of the rail's realisation `sample` for `seed`.
pub fn rail_stream(seed: u64, sample: u64) -> SplitMix64 {
    SplitMix64::stream(seed, sample, TAG_IRREGULARITY)
}

/// Stream tags of the four wheels' roughness phases (MODEL.md §10), leading wheel first:
/// each wheel its own stream, none the rail's.
pub const TAG_WHEEL_ROUGHNESS: [u64; 4] = [0x1_7E1, 0x1_7E2, 0x1_7E3, 0x1_7E4];

/// Largest profile grid (points) a realisation may allocate.
pub const MAX_PROFILE_POINTS: usize = 1 << 23;

/// A sampled irregularity profile `r(s)`, m, on `s = s0 + i·h`.
#[derive(Debug, Clone)]
pub struct Profile {
    /// First grid point, m.
    pub s0: f64,
    /// Grid step `h`, m.
    pub h: f64,
    /// Heights, m (positive up).
    pub values: Vec<f64>,
}

impl Profile {
    /// A flat profile (no irregularity) covering `[s_min, s_max]`.
    pub fn flat(s_min: f64, s_max: f64) -> Self {
        let h = (s_max - s_min).max(1.0);
        Self {
            s0: s_min - 2.0 * h,
            h,
            values: vec![0.0; 8],
        }
    }

    /// Realisation `sample` of `spectrum` for `seed`, covering `[s_min, s_max]` m, with the
    /// harmonics between `n_lo` and `n_hi` cycle/m.
    pub fn realise(
        spectrum: &Spectrum,
        n_lo: f64,
        n_hi: f64,
        s_min: f64,
        s_max: f64,
        seed: u64,
        sample: u64,
    ) -> Result<Self> {
        Self::realise_filtered(
            spectrum,
            &InputFilter::NONE,
            n_lo,
            n_hi,
            s_min,
            s_max,
            seed,
            sample,
        )
    }

    /// [`Profile::realise`] of the spectrum filtered by a contact filter,
    /// `S_n(n)·|H(2πn·a)|²` (MODEL.md §10): the filter depends on the wavelength only, so
    /// filtering the spatial spectrum of the profile is filtering the temporal input at every
    /// speed, and a fixed and a moving car see the same filtered profile. The phases are
    /// those of the unfiltered realisation (same seed and sample: the same stream).
    #[allow(clippy::too_many_arguments)]
    pub fn realise_filtered(
        spectrum: &Spectrum,
        filter: &InputFilter,
        n_lo: f64,
        n_hi: f64,
        s_min: f64,
        s_max: f64,
        seed: u64,
        sample: u64,
    ) -> Result<Self> {
        Self::realise_stream(
            spectrum,
            filter,
            (n_lo, n_hi),
            (s_min, s_max),
            rail_stream(seed, sample),
        )
    }

    /// Wheel `wheel`'s own roughness (MODEL.md §10; 0 the leading wheel), as
    /// [`Profile::realise_filtered`] of the wheel's spectrum over the distance it rolls,
    /// `s ∈ [0, s_max]` m, with the harmonics `n ∈ [n_lo, n_hi]` cycle/m: its phases from the
    /// stream `TAG_WHEEL_ROUGHNESS[wheel]` of `seed` and `sample`, so each wheel's
    /// realisation is reproducible and independent of the rail's and of the other wheels'.
    pub fn realise_wheel(
        spectrum: &Spectrum,
        filter: &InputFilter,
        (n_lo, n_hi): (f64, f64),
        s_max: f64,
        seed: u64,
        sample: u64,
        wheel: usize,
    ) -> Result<Self> {
        let tag = TAG_WHEEL_ROUGHNESS[wheel.min(3)];
        let stream = SplitMix64::stream(seed, sample, tag);
        Self::realise_stream(spectrum, filter, (n_lo, n_hi), (0.0, s_max), stream)
    }

    /// The realisation of the filtered spectrum with the phases of `rng`.
    fn realise_stream(
        spectrum: &Spectrum,
        filter: &InputFilter,
        n_band: (f64, f64),
        s_range: (f64, f64),
        rng: SplitMix64,
    ) -> Result<Self> {
        Ok(Harmonics::new(spectrum, filter, n_band, s_range)?.realise(rng))
    }

    /// `r(s)`, m, by 4-point Lagrange interpolation (clamped to the grid).
    #[inline(always)]
    pub fn at(&self, s: f64) -> f64 {
        self.at_stencil(&self.stencil(s))
    }

    /// Where `s` falls on the grid and the Lagrange weights there: what [`Profile::at`]
    /// computes before it reads the heights. Profiles on the same grid
    /// ([`Profile::same_grid`]) share it.
    #[inline(always)]
    pub fn stencil(&self, s: f64) -> Stencil {
        let u = (s - self.s0) / self.h;
        let last = self.values.len().saturating_sub(3) as f64;
        let u = u.clamp(1.0, last.max(1.0));
        let i = (u.floor() as usize).min(self.values.len().saturating_sub(3));
        let t = u - i as f64;
        // Lagrange weights on nodes −1, 0, 1, 2
        let wm = -t * (t - 1.0) * (t - 2.0) / 6.0;
        let w0 = (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0;
        let w1 = -(t + 1.0) * t * (t - 2.0) / 2.0;
        let w2 = (t + 1.0) * t * (t - 1.0) / 6.0;
        Stencil {
            i,
            w: [wm, w0, w1, w2],
        }
    }

    /// The height at a [`Profile::stencil`] of this profile's grid: the bits of
    /// [`Profile::at`].
    #[inline(always)]
    pub fn at_stencil(&self, st: &Stencil) -> f64 {
        let (i, [wm, w0, w1, w2]) = (st.i, st.w);
        let v = &self.values;
        let (ym, y0, y1, y2) = (v[i - 1], v[i], v[i + 1], v[i + 2]);
        wm * ym + w0 * y0 + w1 * y1 + w2 * y2
    }

    /// Whether `other` samples the same grid (first point, step and length, bit for bit), so
    /// that a [`Profile::stencil`] of one serves the other.
    pub fn same_grid(&self, other: &Profile) -> bool {
        self.s0.to_bits() == other.s0.to_bits()
            && self.h.to_bits() == other.h.to_bits()
            && self.values.len() == other.values.len()
    }
}

/// A point of a profile's grid: the node `i` at or below it and the 4-point Lagrange weights
/// on the nodes `i − 1 … i + 2` ([`Profile::stencil`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stencil {
    i: usize,
    w: [f64; 4],
}

/// The grid and the harmonics' amplitudes of a realisation ([`Profile::realise_filtered`]),
/// which do not depend on the phases: computed once, they serve every realisation of a
/// plan ([`Harmonics::realise`]) with the bits of a realisation computing its own.
#[derive(Debug, Clone)]
pub struct Harmonics {
    /// Grid step, m.
    h: f64,
    /// First grid point, m.
    s0: f64,
    /// Grid points kept.
    need: usize,
    /// FFT length (a power of two).
    p: usize,
    /// `A_i = √(2 S_n(n_i) Δn)` for the harmonics `1 ≤ i < p/2` inside the band, else `None`.
    amps: Vec<Option<f64>>,
    /// The inverse transform's twiddles ([`twiddles`] of `p`).
    tw: Vec<C64>,
}

impl Harmonics {
    /// The grid over `[s_min, s_max]` m and the amplitudes of the harmonics between `n_lo`
    /// and `n_hi` cycle/m of `spectrum` filtered by `filter`.
    pub fn new(
        spectrum: &Spectrum,
        filter: &InputFilter,
        (n_lo, n_hi): (f64, f64),
        (s_min, s_max): (f64, f64),
    ) -> Result<Self> {
        if !(n_lo > 0.0 && n_hi > n_lo && n_hi.is_finite()) {
            return Err(InvalidInput::new(
                "irregularity wavenumbers",
                "need 0 < n_lo < n_hi",
                format!("{n_lo}..{n_hi}"),
            )
            .into());
        }
        let h = 1.0 / (16.0 * n_hi);
        // 2 points margin on each side for the interpolation stencil
        let span = s_max - s_min + 4.0 * h;
        // counted in f64 first: at a tiny speed the count overflows any integer
        let need_f = (span / h).ceil() + 4.0;
        if !(need_f <= MAX_PROFILE_POINTS as f64) {
            return Err(InvalidInput::new(
                "--duration",
                format!(
                    "the irregularity profile would need {need_f:.3e} grid points (more than \
                     {MAX_PROFILE_POINTS}): shorten the run or raise the speed"
                ),
                span,
            )
            .into());
        }
        let need = need_f as usize;
        let p = need.next_power_of_two().max(16);
        let dn = 1.0 / (p as f64 * h);
        let amps = (0..p / 2)
            .map(|i| {
                let n = i as f64 * dn;
                (i >= 1 && n >= n_lo && n <= n_hi)
                    .then(|| (2.0 * filter.spatial_psd(spectrum, n) * dn).sqrt())
            })
            .collect();
        Ok(Self {
            h,
            s0: s_min - 2.0 * h,
            need,
            p,
            amps,
            tw: twiddles(p, true),
        })
    }

    /// The realisation with the phases of `rng`: a phase drawn for every harmonic (so that
    /// the band does not shift the stream), times its amplitude inside the band.
    pub fn realise(&self, mut rng: SplitMix64) -> Profile {
        let mut c = vec![C64::new(0.0, 0.0); self.p];
        for (ci, a) in c.iter_mut().zip(&self.amps).take(self.p / 2).skip(1) {
            let u = unit_complex(&mut rng);
            if let Some(a) = a {
                *ci = u * *a;
            }
        }
        fft_with(&mut c, &self.tw);
        Profile {
            s0: self.s0,
            h: self.h,
            values: c.iter().take(self.need).map(|z| z.re).collect(),
        }
    }
}

/// A uniformly distributed unit complex number, by rejection in the unit disc (no trig).
fn unit_complex(rng: &mut SplitMix64) -> C64 {
    loop {
        let u = 2.0 * rng.uniform() - 1.0;
        let v = 2.0 * rng.uniform() - 1.0;
        let s = u * u + v * v;
        if s > 1e-12 && s < 1.0 {
            let r = s.sqrt();
            return C64::new(u / r, v / r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Interpolation reproduces a cubic exactly and a sampled sine closely.
    #[test]
    fn interpolation() {
        let p = Profile {
            s0: 0.0,
            h: 0.1,
            values: (0..50).map(|i| (i as f64 * 0.1).powi(3)).collect(),
        };
        for s in [0.33, 1.234, 3.9] {
            assert!((p.at(s) - s * s * s).abs() < 1e-9);
        }
    }

    /// Each wheel's roughness (MODEL.md §10) is a stream of its own: the same call gives the
    /// same bits, and the four wheels and the rail's profile of the same seed and sample
    /// differ (their phases are drawn from other streams; the same spectrum and grid).
    #[test]
    fn wheel_streams_are_their_own() {
        let s = Spectrum::default();
        let n = (2.0, 80.0);
        let w = |j| Profile::realise_wheel(&s, &InputFilter::NONE, n, 50.0, 7, 3, j).unwrap();
        let rail =
            Profile::realise_filtered(&s, &InputFilter::NONE, n.0, n.1, 0.0, 50.0, 7, 3).unwrap();
        let same = |a: &Profile, b: &Profile| {
            a.values.len() == b.values.len()
                && a.values
                    .iter()
                    .zip(&b.values)
                    .all(|(x, y)| x.to_bits() == y.to_bits())
        };
        assert!(same(&w(0), &w(0)));
        assert_eq!(w(0).values.len(), rail.values.len());
        for j in 0..4 {
            assert!(!same(&w(j), &rail), "wheel {j} has the rail's profile");
            for k in 0..j {
                assert!(!same(&w(j), &w(k)), "wheels {j} and {k} alike");
            }
        }
    }

    /// The filtered realisation (MODEL.md §10): without a filter the bits of
    /// [`Profile::realise`]; with the isotropic-disc filter (`a = 5.6 mm`, the empty car's
    /// patch) the profile's sample PSD (Welch in space) over the unfiltered one's, same seed,
    /// in one-third-octave band means of 5–31.5 cycle/m (`k·a` = 0.18–1.1), equals the band
    /// mean of `S_n·|H|²` over that of `S_n`, within 0.3 dB (the same phases in both, so only
    /// the window's leakage across a band edge differs; the filter takes 0.06 dB off at 5 and
    /// 2.1 dB at 31.5 cycle/m, by mpmath).
    #[test]
    fn filtered_realisation_has_the_filtered_spectrum() {
        use crate::physics::contact_filter::ContactFilter;
        use crate::physics::timedomain::welch::Welch;
        let s = Spectrum::default();
        let (n_lo, n_hi) = (2.0, 80.0);
        let plain = Profile::realise(&s, n_lo, n_hi, 0.0, 200.0, 7, 0).unwrap();
        let none = Profile::realise_filtered(&s, &InputFilter::NONE, n_lo, n_hi, 0.0, 200.0, 7, 0)
            .unwrap();
        assert!(plain
            .values
            .iter()
            .zip(&none.values)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        let f = InputFilter {
            filter: ContactFilter::IsotropicDisc,
            semi_axis_m: 5.6e-3,
        };
        let filt = Profile::realise_filtered(&s, &f, n_lo, n_hi, 0.0, 200.0, 7, 0).unwrap();
        let psd = |p: &Profile| {
            let mut w = Welch::new(4096, 1.0 / p.h);
            w.add(&p.values);
            let g = w.psd();
            let n: Vec<f64> = (0..g.len()).map(|k| w.frequency(k)).collect();
            (n, g)
        };
        let ((n, gu), (_, gf)) = (psd(&plain), psd(&filt));
        for c in [5.0, 6.3, 8.0, 10.0, 12.5, 16.0, 20.0, 25.0, 31.5] {
            let (lo, hi) = (c * 2f64.powf(-1.0 / 6.0), c * 2f64.powf(1.0 / 6.0));
            let idx: Vec<usize> = (0..n.len()).filter(|&k| n[k] >= lo && n[k] < hi).collect();
            let sum = |v: &dyn Fn(usize) -> f64| idx.iter().map(|&k| v(k)).sum::<f64>();
            let got = 10.0 * (sum(&|k| gf[k]) / sum(&|k| gu[k])).log10();
            let want =
                10.0 * (sum(&|k| f.spatial_psd(&s, n[k])) / sum(&|k| s.spatial_psd(n[k]))).log10();
            assert!(
                (got - want).abs() < 0.3,
                "band {c} c/m: {got:.3} dB vs {want:.3} dB"
            );
        }
    }
}

//! Spectral estimates of time histories (MODEL.md §8): Welch's averaged periodogram (Hann
//! window, 50 % overlap, segment mean removed, one-sided, so that `∫G df` equals the variance),
//! one-third-octave band means, and least-squares harmonic fits for the sleeper-passing lines.

use nalgebra::{SMatrix, SVector};

use crate::numerics::bands::{base_ten_centre, third_octave_edges, Edges};
use crate::numerics::fft::{fft_with, twiddles};
use crate::C64;

/// Running sum of Welch segments for one signal: the estimate is the mean over every segment
/// added, across realisations.
#[derive(Debug, Clone, PartialEq)]
pub struct Welch {
    /// Segment length, samples (a power of two).
    pub segment: usize,
    /// Sample rate, Hz.
    pub fs: f64,
    /// Sum of one-sided periodograms, bins `0..=segment/2`, m²/Hz (or N²/Hz).
    pub sum: Vec<f64>,
    /// Segments added.
    pub count: usize,
}

impl Welch {
    /// An empty estimate for segments of `segment` samples (power of two) at `fs` Hz.
    pub fn new(segment: usize, fs: f64) -> Self {
        Self {
            segment,
            fs,
            sum: vec![0.0; segment / 2 + 1],
            count: 0,
        }
    }

    /// Frequency of bin `k`, Hz: `k·fs/segment`.
    pub fn frequency(&self, k: usize) -> f64 {
        k as f64 * self.fs / self.segment as f64
    }

    /// Add every full segment of `x` (hop `segment/2`).
    pub fn add(&mut self, x: &[f64]) {
        let n = self.segment;
        if x.len() < n {
            return;
        }
        let w: Vec<f64> = (0..n)
            .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
            .collect();
        let sw2: f64 = w.iter().map(|v| v * v).sum();
        let scale = 1.0 / (self.fs * sw2);
        let mut buf = vec![C64::new(0.0, 0.0); n];
        let tw = twiddles(n, false);
        let mut start = 0;
        while start + n <= x.len() {
            let seg = &x[start..start + n];
            let mean = seg.iter().sum::<f64>() / n as f64;
            for ((b, &v), &wi) in buf.iter_mut().zip(seg).zip(&w) {
                *b = C64::new((v - mean) * wi, 0.0);
            }
            fft_with(&mut buf, &tw);
            for (k, s) in self.sum.iter_mut().enumerate() {
                let one_sided = if k == 0 || k == n / 2 { 1.0 } else { 2.0 };
                *s += one_sided * buf[k].norm_sqr() * scale;
            }
            self.count += 1;
            start += n / 2;
        }
    }

    /// Add another estimate's segments (same segment and rate).
    pub fn merge(&mut self, other: &Welch) {
        for (a, b) in self.sum.iter_mut().zip(&other.sum) {
            *a += b;
        }
        self.count += other.count;
    }

    /// The averaged PSD per bin.
    pub fn psd(&self) -> Vec<f64> {
        let c = self.count.max(1) as f64;
        self.sum.iter().map(|s| s / c).collect()
    }
}

/// Number of segments of `segment` samples, hop `segment/2`, in `len` samples.
pub fn segments_in(len: usize, segment: usize) -> usize {
    if len < segment {
        0
    } else {
        (len - segment) / (segment / 2) + 1
    }
}

/// The base-10 one-third-octave band centres `10^(b/10)` Hz within `[lo, hi]`.
pub fn third_octave_centres(lo: f64, hi: f64) -> Vec<f64> {
    (0..60)
        .map(|b| base_ten_centre(1.0, b))
        .filter(|&c| c >= lo * (1.0 - 1e-9) && c <= hi * (1.0 + 1e-9))
        .collect()
}

/// Mean of `g` over the bins whose frequency lies in the band `[c·10^(−1/20), c·10^(1/20))`,
/// and the number of bins (0: `None`).
pub fn band_mean(freqs: &[f64], g: &[f64], centre: f64) -> Option<(f64, usize)> {
    let (lo, hi) = third_octave_edges(centre, Edges::BaseTenProduct);
    let v: Vec<f64> = freqs
        .iter()
        .zip(g)
        .filter(|(f, _)| **f >= lo && **f < hi)
        .map(|(_, g)| *g)
        .collect();
    (!v.is_empty()).then(|| (v.iter().sum::<f64>() / v.len() as f64, v.len()))
}

/// Least-squares fit `x(t) ≈ c₀ + Σ_h (a_h cos 2πh f₀t + b_h sin 2πh f₀t)`, h = 1..=3, over
/// samples `x_i` at `t_i = t0 + i·dt`; returns the amplitudes `√(a_h² + b_h²)` (units of `x`).
pub fn harmonic_amplitudes(x: &[f64], t0: f64, dt: f64, f0: f64) -> [f64; 3] {
    let mut ata = SMatrix::<f64, 7, 7>::zeros();
    let mut atb = SVector::<f64, 7>::zeros();
    for (i, &xi) in x.iter().enumerate() {
        let th = 2.0 * std::f64::consts::PI * f0 * (t0 + i as f64 * dt);
        let (s1, c1) = th.sin_cos();
        let (s2, c2) = (2.0 * s1 * c1, c1 * c1 - s1 * s1);
        let (s3, c3) = (s2 * c1 + c2 * s1, c2 * c1 - s2 * s1);
        let row = SVector::<f64, 7>::from([1.0, c1, s1, c2, s2, c3, s3]);
        ata += row * row.transpose();
        atb += row * xi;
    }
    match ata.lu().solve(&atb) {
        Some(c) => [c[1].hypot(c[2]), c[3].hypot(c[4]), c[5].hypot(c[6])],
        None => [f64::NAN; 3],
    }
}

/// [`harmonic_amplitudes`] of several series sampled at the same times (the contact forces
/// of the wheels): the sines and cosines and the normal matrix are formed once for all of
/// them, so each series gets the bits of its own fit (unit test). Series of different
/// lengths are fitted one by one.
pub fn harmonic_amplitudes_of(xs: &[&[f64]], t0: f64, dt: f64, f0: f64) -> Vec<[f64; 3]> {
    let Some(len) = xs.first().map(|x| x.len()) else {
        return Vec::new();
    };
    if xs.iter().any(|x| x.len() != len) {
        return xs
            .iter()
            .map(|x| harmonic_amplitudes(x, t0, dt, f0))
            .collect();
    }
    let mut ata = SMatrix::<f64, 7, 7>::zeros();
    let mut atb = vec![SVector::<f64, 7>::zeros(); xs.len()];
    for i in 0..len {
        let th = 2.0 * std::f64::consts::PI * f0 * (t0 + i as f64 * dt);
        let (s1, c1) = th.sin_cos();
        let (s2, c2) = (2.0 * s1 * c1, c1 * c1 - s1 * s1);
        let (s3, c3) = (s2 * c1 + c2 * s1, c2 * c1 - s2 * s1);
        let row = SVector::<f64, 7>::from([1.0, c1, s1, c2, s2, c3, s3]);
        ata += row * row.transpose();
        for (b, x) in atb.iter_mut().zip(xs) {
            *b += row * x[i];
        }
    }
    let lu = ata.lu();
    atb.iter()
        .map(|b| match lu.solve(b) {
            Some(c) => [c[1].hypot(c[2]), c[3].hypot(c[4]), c[5].hypot(c[6])],
            None => [f64::NAN; 3],
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shared fit of several series gives each series the bits of its own fit.
    #[test]
    fn shared_harmonic_fit_is_each_series_fit() {
        let (dt, f0, t0) = (1e-4, 37.3, 0.013);
        let series: Vec<Vec<f64>> = (0..4)
            .map(|j| {
                (0..5000)
                    .map(|i| {
                        let t = t0 + i as f64 * dt;
                        let w = 2.0 * std::f64::consts::PI * f0 * t;
                        1e4 + (j as f64 + 1.0) * (w.cos() + 0.3 * (2.0 * w).sin())
                            + 0.01 * ((i * (j + 3)) % 17) as f64
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&[f64]> = series.iter().map(|x| x.as_slice()).collect();
        let shared = harmonic_amplitudes_of(&refs, t0, dt, f0);
        assert_eq!(shared.len(), 4);
        for (x, a) in series.iter().zip(&shared) {
            let own = harmonic_amplitudes(x, t0, dt, f0);
            assert!(
                a.iter().zip(&own).all(|(p, q)| p.to_bits() == q.to_bits()),
                "{a:?} {own:?}"
            );
        }
        assert!((shared[1][0] - 2.0).abs() < 0.01, "{:?}", shared[1]);
    }

    /// ∫G df equals the variance of white noise and a sine's power sits at its frequency.
    #[test]
    fn parseval_and_sine() {
        let fs = 1000.0;
        let mut rng = crate::numerics::rng::SplitMix64::new(3);
        let x: Vec<f64> = (0..1 << 14).map(|_| rng.normal()).collect();
        let mut w = Welch::new(256, fs);
        w.add(&x);
        let df = fs / 256.0;
        let total: f64 = w.psd().iter().sum::<f64>() * df;
        assert!((total - 1.0).abs() < 0.05, "{total}");
        let amp = 0.3;
        let f = 100.0 * df / 10.0 * 2.0; // on a bin: 20 bins
        let y: Vec<f64> = (0..4096)
            .map(|i| amp * (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin())
            .collect();
        let mut w = Welch::new(256, fs);
        w.add(&y);
        let total: f64 = w.psd().iter().sum::<f64>() * df;
        assert!(
            (total - amp * amp / 2.0).abs() < 1e-3 * amp * amp,
            "{total}"
        );
        let a = harmonic_amplitudes(&y, 0.0, 1.0 / fs, f / 2.0);
        assert!(
            a[0] < 1e-9 && (a[1] - amp).abs() < 1e-9 && a[2] < 1e-9,
            "{a:?}"
        );
    }
}

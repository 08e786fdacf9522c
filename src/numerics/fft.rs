//! The radix-2 fast Fourier transform of the time-domain model: the synthesis of
//! irregularity profiles and the periodograms of the Welch estimate.
//!
//! Invariant: the length is a power of two; the transform is unnormalised in both
//! directions (the caller applies `1/P` where it wants it).

use crate::C64;

/// In-place iterative radix-2 FFT of a power-of-two length: `X_k = Σ_n x_n e^{∓2πikn/P}`
/// (`inverse = true` takes the `+` sign, without the `1/P`).
pub fn fft_in_place(x: &mut [C64], inverse: bool) {
    if x.len() < 2 {
        return;
    }
    fft_with(x, &twiddles(x.len(), inverse));
}

/// The twiddles of a length-`n` transform ([`fft_in_place`]; `inverse` as there): the largest
/// stage's `e^{∓2πik/n}`, `k < n/2`, each from one libm `cos` and `sin`. Computed once, they
/// serve every transform of that length and direction ([`fft_with`]) with the same bits.
pub fn twiddles(n: usize, inverse: bool) -> Vec<C64> {
    let sign = if inverse { 1.0 } else { -1.0 };
    (0..n / 2)
        .map(|k| {
            let a = sign * 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            C64::new(a.cos(), a.sin())
        })
        .collect()
}

/// [`fft_in_place`] with its twiddles `tw` ([`twiddles`] of `x.len()` and the direction):
/// the same bits. Panics if `tw` is not of length `x.len()/2`.
pub fn fft_with(x: &mut [C64], tw: &[C64]) {
    let n = x.len();
    if n < 2 {
        return;
    }
    assert!(
        n.is_power_of_two() && tw.len() == n / 2,
        "fft_with: twiddles of another length"
    );
    let bits = n.trailing_zeros();
    for i in 0..n {
        let j = i.reverse_bits() >> (usize::BITS - bits);
        if j > i {
            x.swap(i, j);
        }
    }
    // the stages of up to BLOCK points touch only their aligned block: they run block by
    // block, each block in cache; the butterflies are those of the stage-by-stage sweep and
    // depend only on their own block's values, so the bits are the same
    let block = n.min(BLOCK);
    for chunk in x.chunks_mut(block) {
        stages(chunk, (2, block), tw, n);
    }
    stages(x, (2 * block, n), tw, n);
}

/// Points whose early stages [`fft_with`] runs together (16 KiB of values).
const BLOCK: usize = 1024;

/// The radix-2 stages of lengths `from, 2·from, … ≤ to` over `x` (a whole number of
/// stages' spans) of a length-`n` transform with the twiddles `tw`.
#[inline(always)]
fn stages(x: &mut [C64], (from, to): (usize, usize), tw: &[C64], n: usize) {
    // smaller stages take every (n/len)-th twiddle of the largest
    let mut len = from;
    while len <= to {
        let half = len / 2;
        let stride = n / len;
        for start in (0..x.len()).step_by(len) {
            for k in 0..half {
                let w = tw[k * stride];
                let a = x[start + k];
                let b = x[start + k + half] * w;
                x[start + k] = a + b;
                x[start + k + half] = a - b;
            }
        }
        len *= 2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One set of twiddles serves many transforms of its length and direction with the bits
    /// of each transform computing its own.
    #[test]
    fn shared_twiddles_are_each_transforms_own() {
        for (n, inverse) in [(2usize, false), (64, false), (1024, true)] {
            let tw = twiddles(n, inverse);
            for s in 0..3 {
                let x: Vec<C64> = (0..n)
                    .map(|i| C64::new((i as f64 * 0.37 + s as f64).sin(), (i as f64 * 0.11).cos()))
                    .collect();
                let (mut a, mut b) = (x.clone(), x);
                fft_in_place(&mut a, inverse);
                fft_with(&mut b, &tw);
                assert!(a
                    .iter()
                    .zip(&b)
                    .all(|(p, q)| p.re.to_bits() == q.re.to_bits()
                        && p.im.to_bits() == q.im.to_bits()));
            }
        }
    }

    /// The early stages block by block give the bits of the stage-by-stage sweep over the
    /// whole array, for lengths below, at and above the block, both directions.
    #[test]
    fn blocked_stages_are_the_sweeps_bits() {
        let sweep = |x: &mut [C64], tw: &[C64]| {
            let n = x.len();
            let bits = n.trailing_zeros();
            for i in 0..n {
                let j = i.reverse_bits() >> (usize::BITS - bits);
                if j > i {
                    x.swap(i, j);
                }
            }
            stages(x, (2, n), tw, n);
        };
        for (n, inverse) in [
            (256usize, false),
            (BLOCK, true),
            (8 * BLOCK, false),
            (32 * BLOCK, true),
        ] {
            let tw = twiddles(n, inverse);
            let x: Vec<C64> = (0..n)
                .map(|i| C64::new((i as f64 * 0.37).sin(), (i as f64 * 0.011).cos() - 0.3))
                .collect();
            let (mut a, mut b) = (x.clone(), x);
            fft_with(&mut a, &tw);
            sweep(&mut b, &tw);
            assert!(
                a.iter()
                    .zip(&b)
                    .all(|(p, q)| p.re.to_bits() == q.re.to_bits()
                        && p.im.to_bits() == q.im.to_bits()),
                "n = {n}"
            );
        }
    }

    /// The FFT equals a direct DFT.
    #[test]
    fn fft_matches_dft() {
        let n = 64;
        let x: Vec<C64> = (0..n)
            .map(|i| C64::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()))
            .collect();
        let mut y = x.clone();
        fft_in_place(&mut y, false);
        for (k, yk) in y.iter().enumerate() {
            let d: C64 = x
                .iter()
                .enumerate()
                .map(|(j, xj)| {
                    let a = -2.0 * std::f64::consts::PI * (j * k) as f64 / n as f64;
                    xj * C64::new(a.cos(), a.sin())
                })
                .sum();
            assert!((d - yk).norm() < 1e-10);
        }
    }
}

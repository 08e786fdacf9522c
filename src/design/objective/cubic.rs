//! The Catmull–Rom cubic of one transfer row on one grid interval ([`Cubic`]): the
//! interpolation the sub-grid scan and the certified bound read between grid points.

use crate::C64;

/// The Catmull–Rom interpolant of one transfer row on one grid interval as a cubic in
/// `u ∈ [0, 1]`: `t(u) = a + u·(b + u·(c + u·d))`, per entry. The same polynomial as the
/// weights `c₀…c₃(u)` of `p₀…p₃` (`t(0) = p₁` exactly, `t(1) = p₂`). Stored as real and
/// imaginary parts side by side (`[re₀, im₀, re₁, …]`), so the four entries are evaluated
/// together.
#[derive(Clone, Copy)]
pub(super) struct Cubic {
    pub(super) a: [f64; 8],
    pub(super) b: [f64; 8],
    pub(super) c: [f64; 8],
    pub(super) d: [f64; 8],
}

/// The real and imaginary parts of a transfer row, side by side.
pub(super) fn parts(p: &[C64; 4]) -> [f64; 8] {
    std::array::from_fn(|q| if q % 2 == 0 { p[q / 2].re } else { p[q / 2].im })
}

impl Cubic {
    pub(super) fn new(p0: &[C64; 4], p1: &[C64; 4], p2: &[C64; 4], p3: &[C64; 4]) -> Self {
        let (p0, p1, p2, p3) = (parts(p0), parts(p1), parts(p2), parts(p3));
        Self {
            a: p1,
            b: std::array::from_fn(|q| (p2[q] - p0[q]) * 0.5),
            c: std::array::from_fn(|q| p0[q] - p1[q] * 2.5 + p2[q] * 2.0 - p3[q] * 0.5),
            d: std::array::from_fn(|q| (p1[q] - p2[q]) * 1.5 + (p3[q] - p0[q]) * 0.5),
        }
    }

    /// `Σ_j |t_j(u)|²`: the rows' incoherent sum, what a wheel roughness reads (MODEL.md §10).
    #[inline]
    pub(super) fn sq(&self, u: f64) -> f64 {
        let mut s = 0.0;
        for q in 0..8 {
            let t = ((self.d[q] * u + self.c[q]) * u + self.b[q]) * u + self.a[q];
            s += t * t;
        }
        s
    }

    /// `|Σ_j t_j(u)·p_j|²` with `p₀ = 1` (the leading wheel's phase).
    #[inline]
    pub(super) fn h2(&self, u: f64, p: &[C64; 4]) -> f64 {
        let mut t = [0.0; 8];
        for (q, tq) in t.iter_mut().enumerate() {
            *tq = ((self.d[q] * u + self.c[q]) * u + self.b[q]) * u + self.a[q];
        }
        let (mut re, mut im) = (t[0], t[1]);
        for j in 1..4 {
            let (tr, ti) = (t[2 * j], t[2 * j + 1]);
            re += tr * p[j].re - ti * p[j].im;
            im += tr * p[j].im + ti * p[j].re;
        }
        re * re + im * im
    }
}

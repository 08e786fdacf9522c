//! Real vector kernels of the time-domain integrator: the dot product and `y += f·x` over
//! slices of modal coordinates.
//!
//! Invariant: a fixed summation order, so the same inputs give the same bits on every
//! platform and thread count.

/// `Σ aᵢbᵢ` of two slices of equal length, summed in four interleaved partial sums (so it
/// vectorises) and then pairwise: the same bits on every run.
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    // four partial sums: reassociated on purpose (vectorises), deterministic
    let mut s = [0.0; 4];
    let (ca, ra) = a.split_at(a.len() / 4 * 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        for i in 0..4 {
            s[i] += x[i] * y[i];
        }
    }
    let mut t = (s[0] + s[1]) + (s[2] + s[3]);
    for (x, y) in ra.iter().zip(rb) {
        t += x * y;
    }
    t
}

/// Most rows [`dots`] takes in one pass.
pub const MAX_DOT_ROWS: usize = 8;

/// `out[p] = dot(rows[p·m .. (p+1)·m], x)` for every `p < out.len()`, each with the bits of
/// [`dot`] (the same four partial sums, then the same remainder), the rows in one pass over
/// `x` so their sums run side by side instead of one latency chain after another. More than
/// [`MAX_DOT_ROWS`] rows: one [`dot`] each.
#[inline(always)]
pub fn dots(rows: &[f64], m: usize, x: &[f64], out: &mut [f64]) {
    match out.len() {
        0 => {}
        1 => dots_n::<1>(rows, m, x, out),
        2 => dots_n::<2>(rows, m, x, out),
        3 => dots_n::<3>(rows, m, x, out),
        4 => dots_n::<4>(rows, m, x, out),
        5 => dots_n::<5>(rows, m, x, out),
        6 => dots_n::<6>(rows, m, x, out),
        7 => dots_n::<7>(rows, m, x, out),
        8 => dots_n::<8>(rows, m, x, out),
        _ => {
            for (p, o) in out.iter_mut().enumerate() {
                *o = dot(&rows[p * m..(p + 1) * m], &x[..m]);
            }
        }
    }
}

/// [`dots`] of exactly `P` rows: the rows' blocks of four indexed by one counter whose
/// bound every row shares, so the pass has no bounds checks or branches per row, and each
/// row's four partial sums are one vector (the lanes of a row, never the rows of a lane:
/// the final sums are kept out of this function, [`finish_dots`], so that the compiler's
/// vectoriser cannot group the partial sums across rows).
#[inline(always)]
fn dots_n<const P: usize>(rows: &[f64], m: usize, x: &[f64], out: &mut [f64]) {
    let full = m / 4 * 4;
    let xb = x[..full].as_chunks::<4>().0;
    let nb = xb.len();
    let r: [&[[f64; 4]]; P] = std::array::from_fn(|p| rows[p * m..p * m + full].as_chunks::<4>().0);
    // every row has `nb` blocks by construction; said once, so the pass needs no checks
    assert!(r.iter().all(|rp| rp.len() == nb));
    let mut s = [[0.0f64; 4]; P];
    for (b, xc) in xb.iter().enumerate() {
        for p in 0..P {
            let (rc, sp) = (&r[p][b], &mut s[p]);
            *sp = [
                sp[0] + rc[0] * xc[0],
                sp[1] + rc[1] * xc[1],
                sp[2] + rc[2] * xc[2],
                sp[3] + rc[3] * xc[3],
            ];
        }
    }
    finish_dots(&s, rows, m, x, out);
}

/// The end of [`dots_n`]: each row's partial sums added pairwise, then its remainder past
/// the last block of four, as [`dot`] does. Never inlined: the barrier that keeps the
/// vectoriser from grouping the partial sums across rows.
#[inline(never)]
fn finish_dots<const P: usize>(
    s: &[[f64; 4]; P],
    rows: &[f64],
    m: usize,
    x: &[f64],
    out: &mut [f64],
) {
    let full = m / 4 * 4;
    for (p, o) in out.iter_mut().enumerate().take(P) {
        let sp = &s[p];
        let mut t = (sp[0] + sp[1]) + (sp[2] + sp[3]);
        for (&rk, &xk) in rows[p * m + full..(p + 1) * m].iter().zip(&x[full..m]) {
            t += rk * xk;
        }
        *o = t;
    }
}

/// `y += f[p]·rows[p·m .. (p+1)·m]` for `p = 0, 1, …` in turn, in one pass over `y`: each
/// element gets the bits of [`axpy`] of the rows one after another (the same products, added
/// in the same order).
#[inline(always)]
pub fn axpy_rows(f: &[f64], rows: &[f64], m: usize, y: &mut [f64]) {
    match f.len() {
        0 => {}
        1 => axpy_rows_n::<1>(f, rows, m, y),
        2 => axpy_rows_n::<2>(f, rows, m, y),
        3 => axpy_rows_n::<3>(f, rows, m, y),
        4 => axpy_rows_n::<4>(f, rows, m, y),
        5 => axpy_rows_n::<5>(f, rows, m, y),
        6 => axpy_rows_n::<6>(f, rows, m, y),
        _ => {
            for (p, &fp) in f.iter().enumerate() {
                axpy(fp, &rows[p * m..(p + 1) * m], y);
            }
        }
    }
}

/// [`axpy_rows`] of exactly `P` rows.
#[inline(always)]
fn axpy_rows_n<const P: usize>(f: &[f64], rows: &[f64], m: usize, y: &mut [f64]) {
    let y = &mut y[..m];
    let r: [&[f64]; P] = std::array::from_fn(|p| &rows[p * m..(p + 1) * m]);
    let f: [f64; P] = std::array::from_fn(|p| f[p]);
    // every row has `m` elements by construction; said once, so the pass needs no checks
    assert!(r.iter().all(|rp| rp.len() == y.len()));
    for (k, yk) in y.iter_mut().enumerate() {
        let mut v = *yk;
        for p in 0..P {
            v += f[p] * r[p][k];
        }
        *yk = v;
    }
}

/// `y += f·x`, elementwise over the common length.
#[inline(always)]
pub fn axpy(f: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += f * xi;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`dots`] gives each row the bits of [`dot`], for lengths with and without a
    /// remainder and for more rows than one pass takes.
    #[test]
    fn dots_are_the_bits_of_dot() {
        for (m, np) in [
            (273, 5),
            (273, 6),
            (7, 3),
            (3, 1),
            (16, 10),
            (9, 8),
            (5, 2),
            (4, 7),
        ] {
            let x: Vec<f64> = (0..m).map(|k| (k as f64 * 0.37).sin()).collect();
            let rows: Vec<f64> = (0..np * m).map(|k| (k as f64 * 1.3).cos() * 1e-3).collect();
            let mut out = vec![0.0; np];
            dots(&rows, m, &x, &mut out);
            for p in 0..np {
                let d = dot(&rows[p * m..(p + 1) * m], &x);
                assert_eq!(out[p].to_bits(), d.to_bits(), "m={m} p={p}");
            }
        }
    }

    /// [`axpy_rows`] gives every element the bits of [`axpy`] of the rows in turn, for
    /// every row count it specialises and beyond, lengths with and without a remainder.
    #[test]
    fn axpy_rows_are_the_bits_of_axpy_in_turn() {
        for m in [273, 7, 3, 1] {
            for np in 0..=8 {
                let rows: Vec<f64> = (0..np * m).map(|k| (k as f64 * 1.3).cos() * 1e-3).collect();
                let f: Vec<f64> = (0..np)
                    .map(|p| -(p as f64 * 0.7 + 0.1).sin() * 3e4)
                    .collect();
                let y0: Vec<f64> = (0..m).map(|k| (k as f64 * 0.37).sin()).collect();
                let mut one = y0.clone();
                for p in 0..np {
                    axpy(f[p], &rows[p * m..(p + 1) * m], &mut one);
                }
                let mut fused = y0.clone();
                axpy_rows(&f, &rows, m, &mut fused);
                for k in 0..m {
                    assert_eq!(one[k].to_bits(), fused[k].to_bits(), "m={m} np={np} k={k}");
                }
            }
        }
    }
}

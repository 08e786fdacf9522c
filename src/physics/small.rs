//! Small dense complex systems solved by Gaussian elimination with partial pivoting, on
//! fixed-size arrays (no allocation): the 4×4 wheel–rail coupled solve
//! ([`crate::physics::coupled`]) and the condensation of the 10-DOF vehicle onto its
//! wheelsets ([`crate::physics::vehicle`]).

use crate::C64;

const Z: C64 = C64 { re: 0.0, im: 0.0 };

/// Solve `A·X = B` for `M` right-hand sides by Gaussian elimination with partial pivoting.
/// `None` when a pivot is negligible against the largest entry of `A` (relative 1e-14,
/// singular) or the result is not finite.
#[allow(clippy::needless_range_loop)]
pub fn solve_small_multi<const N: usize, const M: usize>(
    mut a: [[C64; N]; N],
    mut b: [[C64; M]; N],
) -> Option<[[C64; M]; N]> {
    let mag = |z: C64| z.re.abs() + z.im.abs();
    let scale = a.iter().flatten().fold(0.0_f64, |s, v| s.max(mag(*v)));
    // reciprocal pivots: the back substitution multiplies instead of dividing
    let mut rpiv = [Z; N];
    for col in 0..N {
        let (mut p, mut best) = (col, mag(a[col][col]));
        for i in col + 1..N {
            let m = mag(a[i][col]);
            if m > best {
                (p, best) = (i, m);
            }
        }
        if !(best > 1e-14 * scale) {
            return None;
        }
        a.swap(col, p);
        b.swap(col, p);
        let inv = C64::new(1.0, 0.0) / a[col][col];
        rpiv[col] = inv;
        for r in col + 1..N {
            let f = a[r][col] * inv;
            if f == Z {
                continue;
            }
            for c in col + 1..N {
                let v = a[col][c];
                a[r][c] -= f * v;
            }
            for m in 0..M {
                let v = b[col][m];
                b[r][m] -= f * v;
            }
        }
    }
    let mut x = [[Z; M]; N];
    for r in (0..N).rev() {
        for m in 0..M {
            let mut s = b[r][m];
            for c in r + 1..N {
                s -= a[r][c] * x[c][m];
            }
            x[r][m] = s * rpiv[r];
        }
    }
    x.iter().flatten().all(|v| v.is_finite()).then_some(x)
}

/// Solve `A·x = b` (one right-hand side, [`solve_small_multi`]).
pub fn solve_small<const N: usize>(a: [[C64; N]; N], b: [C64; N]) -> Option<[C64; N]> {
    solve_small_multi(a, b.map(|v| [v])).map(|x| x.map(|r| r[0]))
}

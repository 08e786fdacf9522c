//! Helpers shared by the integration tests (each test file that needs them declares
//! `mod common;`): running the `sleeper` binary, and reading a directory tree.
#![allow(dead_code)] // each test crate uses only some of them

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use sleeper_spacing::C64;

/// Run the `sleeper` binary with `args`: `(exit code, stdout, stderr)` (code −1 if killed).
pub fn sleeper(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_sleeper"))
        .args(args)
        .output()
        .expect("run sleeper");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Every file below `dir` (relative path → bytes).
pub fn tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(base: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(base).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A fresh, empty scratch directory `sleeper-<tag>-<pid>-<name>` under the system temp dir.
pub fn scratch(tag: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sleeper-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `sleeper run STUDY --out OUT EXTRA…`, which must succeed: its stdout.
pub fn run_study(study: &Path, out: &Path, extra: &[&str]) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_sleeper"))
        .arg("run")
        .arg(study)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The inode of a file (to tell a reused file from a rewritten one).
pub fn inode(p: &Path) -> u64 {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(p).unwrap().ino()
}

/// Largest entry difference of two 2×2 complex blocks relative to `b`'s largest entry.
pub fn max_rel(a: &[[C64; 2]; 2], b: &[[C64; 2]; 2]) -> f64 {
    let s = b.iter().flatten().fold(0.0_f64, |s, z| s.max(z.norm()));
    let mut e = 0.0_f64;
    for i in 0..2 {
        for j in 0..2 {
            e = e.max((a[i][j] - b[i][j]).norm() / s);
        }
    }
    e
}

/// The two floats around the root of the determinant of the leading block (over `θ₀, w₁,
/// θ₁`, real for the paper's lossless Euler rail) of `model`'s simply supported track with a
/// point at `x_p` inside the first bay: `(lo, hi, pinned–clamped estimate)`, rad/s. The block LU's pivot is
/// at rounding level at one of them, so the dense fallback answers there
/// (`tests/track_exact.rs`, `tests/lanes.rs`).
pub fn leading_block_root(
    model: &sleeper_spacing::physics::model::Model,
    x_p: f64,
) -> (f64, f64, f64) {
    use sleeper_spacing::physics::beam::euler_segment;
    let x_s1 = model.layout.sleeper_positions()[0];
    let ei = C64::new(model.rail.bending_stiffness(), 0.0);
    let m = model.rail.mass_per_length_kg_per_m;
    // det of the leading block over (θ0, w1, θ1): segments [0, x_p], [x_p, x_s1], w0 = 0.
    let det = |omega: f64| -> f64 {
        let k1 = euler_segment(ei, m, x_p, omega);
        let k2 = euler_segment(ei, m, x_s1 - x_p, omega);
        let a = [
            [k1[1][1], k1[1][2], k1[1][3]],
            [k1[2][1], k1[2][2] + k2[0][0], k1[2][3] + k2[0][1]],
            [k1[3][1], k1[3][2] + k2[1][0], k1[3][3] + k2[1][1]],
        ];
        let d = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
        d.re
    };
    let w0 = (3.9266 / x_s1).powi(2) * (model.rail.bending_stiffness() / m).sqrt();
    let (mut lo, mut hi) = (0.9 * w0, 1.1 * w0);
    assert!(
        det(lo).signum() != det(hi).signum(),
        "no sign change around {w0}"
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if det(mid).signum() == det(lo).signum() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (lo, hi, w0)
}

/// The two-layer support of the condensed-run and lane tests: pad – 140 kg sleeper – layer
/// (1e8 N/m, 8e4 N·s/m, loss factor 1).
pub fn two_layer_support() -> sleeper_spacing::physics::model::Support {
    use sleeper_spacing::physics::model::{Support, SupportLayer};
    Support {
        layer: Some(SupportLayer {
            sleeper_mass_kg: 140.0,
            stiffness_n_per_m: 1.0e8,
            damping_n_s_per_m: 8.0e4,
            pad_loss_factor: None,
            loss_factor: Some(1.0),
        }),
        ..Support::default()
    }
}

//! Batch runs: kill-and-resume and shard/merge give byte-identical results.

use crate::common::{run_study, scratch, sleeper_cmd, tree};

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

const STUDY: &str = r#"
name = "batch-check"
[envelope]
speeds_kmh = [40, 60, 80]
loads = ["AW0", "AW3"]
positions = 2
# the grid search with its local polish (the default is the certified search)
certify = 0
[search]
sleepers = [78, 89]
[[line_types]]
name = "urban"
description = "test line"
cost_per_sleeper = 100.0
[[line_types]]
name = "slow"
description = "test line, low speed"
[line_types.envelope]
speeds_kmh = [10, 20]
[figures]
sleepers = [83]
"#;

fn assert_same(a: &Path, b: &Path) {
    let (ta, tb) = (tree(a), tree(b));
    let ka: Vec<_> = ta.keys().collect();
    let kb: Vec<_> = tb.keys().collect();
    assert_eq!(ka, kb, "same files");
    for (k, v) in &ta {
        assert!(v == &tb[k], "{} differs", k.display());
    }
}

fn count_cases(out: &Path) -> usize {
    ["urban", "slow"]
        .iter()
        .map(|l| {
            std::fs::read_dir(out.join("batch-check/cases").join(l))
                .map(|r| {
                    r.filter(|e| {
                        e.as_ref()
                            .map(|e| e.file_name().to_string_lossy().ends_with(".json"))
                            .unwrap_or(false)
                    })
                    .count()
                })
                .unwrap_or(0)
        })
        .sum()
}

#[test]
fn killed_run_resumes_to_identical_results() {
    let base = scratch("batch", "kill");
    let study = base.join("study.toml");
    std::fs::write(&study, STUDY).unwrap();
    let plain = base.join("plain");
    let out1 = run_study(&study, &plain, &[]);
    assert!(out1.contains("24 computed"), "{out1}");
    assert!(plain.join("batch-check/report.md").is_file());
    assert!(plain.join("batch-check/study.resolved.json").is_file());
    // each line type's section says that the worst-speed refinement is a local search
    let md = std::fs::read_to_string(plain.join("batch-check/report.md")).unwrap();
    assert_eq!(
        md.matches("The worst speed is refined by Brent").count(),
        2,
        "{md}"
    );
    // start again, kill it once some (not all) cases are written
    let resumed = base.join("resumed");
    let mut child = sleeper_cmd()
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(&resumed)
        .args(["--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while count_cases(&resumed) < 3 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    let _ = child.wait();
    let done = count_cases(&resumed);
    assert!(done >= 3, "the run wrote cases before it was killed");
    assert!(done < 24, "killed mid-way (done {done})");
    assert!(
        !resumed.join("batch-check/report.md").exists(),
        "no report from a partial run"
    );
    let out2 = run_study(&study, &resumed, &[]);
    assert!(out2.contains(&format!("{done} reused")), "{out2}");
    assert_same(&plain, &resumed);
    // a changed study does not reuse the old cases
    std::fs::write(&study, STUDY.replace("[40, 60, 80]", "[40, 80]")).unwrap();
    let out3 = run_study(&study, &resumed, &[]);
    assert!(
        out3.contains("12 reused"),
        "only the unchanged line type is reused: {out3}"
    );
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn shards_merge_to_one_run() {
    let base = scratch("batch", "shards");
    let study = base.join("study.toml");
    std::fs::write(&study, STUDY).unwrap();
    let plain = base.join("plain");
    run_study(&study, &plain, &["--threads", "2"]);
    let mut froms = Vec::new();
    for k in 0..3 {
        let d = base.join(format!("shard-{k}"));
        let out = run_study(
            &study,
            &d,
            &["--shard", &format!("{k}/3"), "--threads", "1"],
        );
        assert!(out.contains("8 in this run"), "{out}");
        assert!(!d.join("batch-check/report.md").exists());
        froms.push(d);
    }
    let merged = base.join("merged");
    let mut cmd = sleeper_cmd();
    cmd.arg("merge").arg(&study).arg("--out").arg(&merged);
    for f in &froms {
        cmd.arg("--from").arg(f);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same(&plain, &merged);
    // merging with a shard missing is an error naming the missing cases
    let mut cmd = sleeper_cmd();
    cmd.arg("merge")
        .arg(&study)
        .arg("--out")
        .arg(base.join("partial"));
    cmd.arg("--from").arg(&froms[0]);
    let o = cmd.output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
    let _ = std::fs::remove_dir_all(&base);
}

/// A count case's fingerprint changes with `[model.wheel_roughness]` (MODEL.md §10), so a
/// resumed study does not reuse a case computed without it, and an absent key leaves the
/// fingerprint (and the resolved model's JSON) as they were.
#[test]
fn wheel_roughness_changes_the_count_fingerprint() {
    use sleeper_spacing::study::batch::Kind;
    use sleeper_spacing::study::spec::parse_study;
    let base = "name = \"x\"\n[search]\nsleepers = [80, 82]\n[[line_types]]\nname = \"a\"\n";
    let wheel = "[model.wheel_roughness]\nkind = \"table\"\npoints = [\
                 { n_cycles_per_m = 10.0, psd = 1e-10 }, { n_cycles_per_m = 100.0, psd = 1e-13 }]\n";
    let fp = |text: &str| {
        let s = parse_study(text).unwrap().resolve("x").unwrap();
        let json = serde_json::to_string(&s.model).unwrap();
        (Kind::Count { n: 81 }.fingerprint(&s, 0), json)
    };
    let (plain, plain_json) = fp(base);
    let (with, with_json) = fp(&format!("{base}{wheel}"));
    assert_ne!(plain, with);
    assert!(!plain_json.contains("wheel_roughness"));
    assert!(with_json.contains("wheel_roughness"));
    let (again, _) = fp(base);
    assert_eq!(plain, again);
}

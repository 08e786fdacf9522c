//! The report's noise section (`[noise]`, MODEL.md §10) end to end: its numbers are those of
//! `sleeper noise` run by hand at the worst case it names, and that case is the loudest of the
//! envelope; every `[noise]` key reaches it; it is absent without `[noise]`; a resumed study
//! reuses its cases (shared between line types of one envelope), and line types of other
//! envelopes on one track solve each car position's field once; bad keys are refused by
//! `run` before anything is written.

use crate::common::{read_results, run_study, scratch, sleeper, tree};

use std::path::Path;

/// Two line types of one envelope (their noise cases are shared), two counts, every count in
/// the top; `[noise]` with every key that acts on a support without a sleeper mass set to
/// something other than its default. The smallest study that shows a ranking and a worst
/// case over two speeds, two loads and two car positions.
const STUDY: &str = r#"
name = "noise-check"
[envelope]
speeds_kmh = [60, 80]
loads = ["AW0", "AW3"]
positions = 2
certify = 0
refine = false
[search]
sleepers = [90, 91]
top = 2
[[line_types]]
name = "a"
description = "test line"
[[line_types]]
name = "b"
description = "test line, same envelope"
[figures]
sleepers = [91]
[noise]
band_hz = [630, 1600]
rail_radiating_width_m = 0.2
rail_radiation_ratio = [[500, 0.5], [1000, 1.0], [2000, 1.5]]
points_per_wavelength = 8
"#;

/// `STUDY` without its `[noise]` table.
fn without_noise() -> String {
    STUDY[..STUDY.find("[noise]").unwrap()].to_string()
}

fn csv_rows(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

/// `sleeper noise` at a case, with the study file: its CSV rows without the header.
fn noise_by_hand(study: &Path, n: &str, speed: &str, load: &str) -> Vec<Vec<String>> {
    let s = study.to_str().unwrap();
    let (code, out, err) = sleeper(&[
        "noise",
        "--sleepers",
        n,
        "--speed",
        speed,
        "--load",
        load,
        "--study",
        s,
    ]);
    assert_eq!(code, 0, "{err}");
    csv_rows(&out)[1..].to_vec()
}

/// The section's table equals `sleeper noise` at the worst case it names, field for field
/// (the same formatting of the same numbers, so bit for bit), for both counts; that case's
/// A-weighted total is the largest over the envelope's speeds × loads (each also run by
/// hand); the section is in report.md and results.json; the keys act (the radiation table's
/// σ is in the table, the band has the five bands 630–1600 Hz). A rerun reuses every case,
/// and a removed noise case comes back with the same bytes; an edited one is read, not
/// recomputed.
#[test]
fn section_equals_sleeper_noise_and_resumes() {
    let base = scratch("noise_report", "equal");
    let study = base.join("study.toml");
    std::fs::write(&study, STUDY).unwrap();
    let out = base.join("out");
    run_study(&study, &out, &[]);
    let sd = out.join("noise-check");
    let table = std::fs::read_to_string(sd.join("tables/a_noise.csv")).unwrap();
    let rows = csv_rows(&table);
    let head = &rows[0];
    use sleeper_spacing::study::report::commands::csv::{NOISE_CASE_HEADER, NOISE_HEADER};
    assert_eq!(
        head[..2].join(","),
        sleeper_spacing::study::report::noise::NOISE_TABLE_HEAD
    );
    assert_eq!(
        head[2..16].join(","),
        format!("{NOISE_HEADER},{NOISE_CASE_HEADER}")
    );
    assert_eq!(head[16], "a_weighting_db");
    let body = &rows[1..];
    assert_eq!(body.len(), 2 * 5, "two counts × five bands");
    let bands: Vec<&str> = body[..5].iter().map(|r| r[2].as_str()).collect();
    assert_eq!(bands, ["630", "800", "1000", "1250", "1600"]);
    for count in body.chunks(5) {
        let (n, speed, load) = (&count[0][1], &count[0][12], &count[0][13]);
        let hand = noise_by_hand(&study, n, speed, load);
        assert_eq!(hand.len(), count.len());
        for (r, h) in count.iter().zip(&hand) {
            assert_eq!(r[2..16], h[..], "N = {n} at {speed} km/h, {load}");
        }
        // the worst case: no other speed and load of the envelope is louder (each by hand is
        // the worst over the two car positions)
        let worst: f64 = count[0][11].parse().unwrap();
        for v in ["60", "80"] {
            for l in ["AW0", "AW3"] {
                let other: f64 = noise_by_hand(&study, n, v, l)[0][9].parse().unwrap();
                assert!(other <= worst, "N = {n}: {v} km/h {l} {other} > {worst}");
            }
        }
        // the radiation table acts: σ at 1000 Hz is its value 1.0 (log-log between pairs)
        let s1000: f64 = count[2][6].parse().unwrap();
        assert!((s1000 - 1.0).abs() < 1e-12, "σ(1000) = {s1000}");
    }
    let md = std::fs::read_to_string(sd.join("report.md")).unwrap();
    assert_eq!(md.matches("### Rolling noise from the track").count(), 2);
    assert!(sd.join("figures/a_noise.svg").is_file());
    let r = read_results(&sd);
    let sec = r.lines[0].noise.as_ref().expect("noise section");
    let ranked: Vec<usize> = r.lines[0]
        .sweep
        .ranked()
        .iter()
        .map(|w| w.sleepers)
        .collect();
    let noise_counts: Vec<usize> = sec.cases.iter().map(|c| c.sleepers).collect();
    assert_eq!(noise_counts, ranked, "the top counts in rank order");
    // both line types share one envelope: their case files hold the same case
    let case = |l: &str| std::fs::read_to_string(sd.join(format!("cases/{l}/noise/000091.json")));
    let (ca, cb) = (case("a").unwrap(), case("b").unwrap());
    assert_eq!(
        ca.replace("\"line_type\": \"a\"", "\"line_type\": \"b\""),
        cb
    );

    // a rerun reuses every case: same bytes
    let first = tree(&sd);
    let again = run_study(&study, &out, &[]);
    assert!(again.contains("0 computed"), "{again}");
    assert_eq!(tree(&sd), first);
    // a removed noise case is computed again, to the same bytes
    let p = sd.join("cases/a/noise/000090.json");
    std::fs::remove_file(&p).unwrap();
    run_study(&study, &out, &[]);
    assert_eq!(tree(&sd), first);
    // an edited case (its fingerprint kept) is read, not computed: the report shows it
    let edited = ca.replacen("\"total_lwa_db\": ", "\"total_lwa_db\": 1", 1);
    assert_ne!(edited, ca);
    std::fs::write(sd.join("cases/a/noise/000091.json"), &edited).unwrap();
    run_study(&study, &out, &[]);
    let table2 = std::fs::read_to_string(sd.join("tables/a_noise.csv")).unwrap();
    assert_ne!(table2, table, "the edited case was read");
}

/// Without `[noise]` there is no noise section, table, figure, case or JSON key.
#[test]
fn section_absent_without_noise() {
    let base = scratch("noise_report", "absent");
    let study = base.join("study.toml");
    let text = without_noise().replace("sleepers = [90, 91]", "sleepers = [91, 91]");
    std::fs::write(&study, text).unwrap();
    let out = base.join("out");
    run_study(&study, &out, &[]);
    let sd = out.join("noise-check");
    for (p, bytes) in tree(&sd) {
        let name = p.to_string_lossy().to_string();
        assert!(
            !name.contains("noise/") && !name.contains("_noise"),
            "{name}"
        );
        let text = String::from_utf8_lossy(&bytes);
        assert!(!text.contains("Rolling noise"), "{name}");
        assert!(!text.contains("\"noise\""), "{name}");
    }
}

/// A study ranked by the noise statistic `sound_power_a` finishes: its report is written
/// (every case file reads back, every result finite), the ranking is in dB(A), a count's
/// worst case names the loudest A-weighted band of its spectrum, and a rerun reuses every
/// case. A number field of a case that is not finite is written as `null` and leaves the case
/// unreadable: the run says so (exit 1) instead of stopping silently with exit 0.
#[test]
fn noise_statistic_study_finishes_and_resumes() {
    let base = scratch("noise_report", "statistic");
    let study = base.join("study.toml");
    let text = STUDY
        .replace("certify = 0\n", "statistic = \"sound_power_a\"\n")
        .replace("refine = false\n", "");
    std::fs::write(&study, text).unwrap();
    let out = base.join("out");
    let first = run_study(&study, &out, &[]);
    assert!(first.contains("report: "), "{first}");
    let sd = out.join("noise-check");
    let r = read_results(&sd);
    let ranking = std::fs::read_to_string(sd.join("tables/a_ranking.csv")).unwrap();
    assert!(
        ranking.contains(",db_a_re_1pw,"),
        "the ranking's unit: {ranking}"
    );
    for (p, bytes) in tree(&sd.join("cases")) {
        let text = String::from_utf8_lossy(&bytes);
        assert!(
            !text.contains("\"frequency_hz\": null"),
            "{}: a frequency not finite",
            p.display()
        );
    }
    let bands = [630.0, 800.0, 1000.0, 1250.0, 1600.0];
    for row in &r.lines[0].sweep.rows {
        let d = &row.result;
        assert!(
            bands.contains(&d.worst.frequency_hz),
            "{}",
            d.worst.frequency_hz
        );
        for p in &d.per_position {
            assert!(bands.contains(&p.frequency_hz), "{}", p.frequency_hz);
        }
    }
    let second = run_study(&study, &out, &[]);
    assert!(second.contains(" 0 computed"), "{second}");
    assert!(second.contains("report: "), "{second}");
}

/// Bad `[noise]` keys are refused by `run` naming the key, exit 2, nothing written.
#[test]
fn bad_noise_keys_refused_by_run() {
    let base = scratch("noise_report", "bad");
    let cases = [
        (
            "rail_radiating_width_m = -1",
            "noise.rail_radiating_width_m",
        ),
        ("points_per_wavelength = 2", "noise.points_per_wavelength"),
        (
            "rail_radiation_ratio = [[1000, -1]]",
            "noise.rail_radiation_ratio",
        ),
        ("band_hz = [500, 2500]", "noise.band_hz"),
        ("colour = 3", "noise"),
    ];
    for (i, (line, field)) in cases.iter().enumerate() {
        let study = base.join(format!("bad{i}.toml"));
        std::fs::write(&study, format!("{}[noise]\n{line}\n", without_noise())).unwrap();
        let out = base.join(format!("out{i}"));
        let (code, stdout, err) = sleeper(&[
            "run",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, 2, "{line}: {err}");
        assert!(stdout.is_empty(), "{line}: {stdout}");
        assert_eq!(err.lines().count(), 1, "{line}: {err}");
        assert!(err.contains(field), "{line}: {err}");
        assert!(!out.exists(), "{line}: nothing written");
    }
}

/// Two line types of one track whose envelopes differ only in their speeds and loads, with
/// the same two counts in their top: each count's field (one plan of its two car positions)
/// is solved once for both (`Progress::noise_solved`: 4 fields from 2 bases), and every case
/// is the one `api::noise` computes alone at its worst speed and load, bit for bit. A
/// resumed run solves none; with one line type's case removed, its field is solved from its
/// own basis (the other line type's case is on disk) and the case file comes back byte for
/// byte.
#[test]
fn line_types_share_the_bases_of_their_fields() {
    use sleeper_spacing::api::{noise, parse_study, resolve, run_study, NoiseRequest, RunRequest};
    use sleeper_spacing::study::batch::Progress;
    use std::sync::Mutex;
    /// The `noise_solved` calls of a run.
    struct Heard(Mutex<Vec<(usize, usize)>>);
    impl Progress for Heard {
        fn case_done(&self, _study: usize) {}
        fn noise_solved(&self, _study: usize, fields: usize, bases: usize) {
            self.0.lock().unwrap().push((fields, bases));
        }
    }
    let text = r#"
name = "noise-share"
[envelope]
positions = 2
certify = 0
refine = false
[search]
sleepers = [90, 91]
top = 2
[[line_types]]
name = "slow"
description = "test line"
[line_types.envelope]
speeds_kmh = [40]
loads = ["AW0"]
[[line_types]]
name = "fast"
description = "test line, other speeds and loads"
[line_types.envelope]
speeds_kmh = [60, 80]
loads = ["AW1", "AW3"]
[figures]
sleepers = [91]
[noise]
band_hz = [1000, 1000]
points_per_wavelength = 4
"#;
    let base = scratch("noise_report", "share");
    let out = base.join("out");
    let run = || {
        let heard = Heard(Mutex::new(Vec::new()));
        let req = RunRequest {
            studies: vec![resolve(text, "noise-share", "share").unwrap()],
            out: out.clone(),
            shard: None,
            threads: None,
        };
        run_study(&req, &heard, &sleeper_spacing::study::report::render).unwrap();
        heard.0.into_inner().unwrap()
    };
    assert_eq!(run(), [(4, 2)], "2 line types × 2 counts, 2 bases");
    let sd = out.join("noise-share");
    let r = read_results(&sd);
    let spec = parse_study(text, "share").unwrap();
    for line in &r.lines {
        let sec = line.noise.as_ref().expect("noise section");
        assert_eq!(sec.cases.len(), 2);
        for c in &sec.cases {
            let alone = noise(&NoiseRequest {
                study: spec.clone(),
                sleepers: c.sleepers,
                speed_kmh: c.speed_kmh,
                load: c.load.clone(),
                threads: None,
            })
            .unwrap();
            let json = |s| serde_json::to_string(s).unwrap();
            assert_eq!(
                json(&c.spectrum),
                json(&alone.spectrum),
                "N = {}",
                c.sleepers
            );
        }
    }
    let first = tree(&sd);
    assert_eq!(run(), [(0, 0)], "a resumed run solves no field");
    let p = sd.join("cases/fast/noise/000090.json");
    std::fs::remove_file(&p).unwrap();
    assert_eq!(run(), [(1, 1)], "the other line type's case is on disk");
    assert_eq!(tree(&sd), first);
}

//! The store of cached case files: one fingerprint, path, load and save code path for every
//! kind of case a study computes ([`Kind`]: a count, the moving car at a count, a pattern
//! search, the moving car on a pattern winner, the sound power of a count or of a pattern
//! winner).
//!
//! Every file lives under `<out>/<study>/cases/<line type>/`, is pretty JSON with a final
//! newline, and carries the fingerprint of what it depends on; a file is reused only when
//! that fingerprint matches, so a resumed run or a merge computes only what is missing and
//! never reuses a case of another model, line type, setting or method. Files are written
//! atomically ([`write_atomic`]), so a killed run leaves whole files or none.

use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::design::pattern::PatternSpec;
use crate::design::verify_td::TimeDomainCase;
use crate::error::Result;
use crate::study::results::{CaseResult, NoiseCaseFile, PatternCaseFile, TimeDomainCaseFile};
use crate::study::spec::{fnv1a_hex, ResolvedStudy};

use super::files::write_atomic;
use super::io_err;

/// The version of the time-domain check's method, part of a time-domain case's
/// fingerprint: a case file of an older method (another step limit, reference or car choice)
/// is simulated again, not reused. 2: the coupled step limit, the Hann-kernel reference with
/// the position count raised to convergence, the worst car of a fleet. 3: the largest rail
/// seat load recorded.
pub const TIME_DOMAIN_METHOD: u32 = 3;

/// What a pattern case computes, raised when that changes so that a resumed run does not
/// reuse a case file of the former computation: 2 = the independent check on the same car
/// positions for both layouts; 3 = the search under the tolerance samples by default
/// (`search_under`), with the nominal search beside it.
pub const PATTERN_CASE_VERSION: u32 = 3;

/// What a noise case computes, raised when that changes so that a resumed run does not
/// reuse a case file of the former computation.
pub const NOISE_CASE_VERSION: u32 = 1;

/// A kind of cached case of one line type, with what its file name and fingerprint need.
#[derive(Debug, Clone, Copy)]
pub enum Kind<'a> {
    /// A count's objective and EN 15461 decay spectrum ([`CaseResult`]): `<N>.json` (count
    /// zero-padded so listings sort). Fingerprint: the model and the line type (not the
    /// other line types, the figures or the search settings).
    Count { n: usize },
    /// The moving car at a count ([`TimeDomainCaseFile`]): `time_domain/<N>.json`.
    /// Fingerprint: the count's, the case (count, worst speed, worst load, worst car), the
    /// simulation settings (`top` left out: it chooses cases, it does not change one) and
    /// [`TIME_DOMAIN_METHOD`].
    TimeDomain { case: &'a TimeDomainCase },
    /// A pattern search ([`PatternCaseFile`]): `pattern/<family>-<N>.json` (family without
    /// `:`, [`crate::design::pattern::file_label`]). Fingerprint: the count's, the search
    /// settings, the count and [`PATTERN_CASE_VERSION`].
    Pattern { spec: &'a PatternSpec, n: usize },
    /// The moving car on a pattern winner ([`TimeDomainCaseFile`]):
    /// `time_domain/pattern-<family>-<N>.json`, beside the regular counts' time-domain cases.
    /// Fingerprint: the regular case's time-domain fingerprint and the winner's sleeper
    /// positions (their bits).
    PatternTimeDomain {
        spec: &'a PatternSpec,
        case: &'a TimeDomainCase,
        positions_m: &'a [f64],
    },
    /// The sound power of a count at the worst A-weighted case of the envelope
    /// ([`NoiseCaseFile`], `[noise]`): `noise/<N>.json`. Fingerprint: the model, the count,
    /// the noise settings, the line type's envelope and [`NOISE_CASE_VERSION`] (not the line
    /// type's name: line types of one envelope share the case).
    Noise { n: usize },
    /// The sound power of a pattern winner ([`NoiseCaseFile`]):
    /// `noise/pattern-<family>-<N>.json`, its car at the pattern's positions along the track;
    /// or (`positions_m` `None`) of the regular layout it is compared with,
    /// `noise/regular-<family>-<N>.json`, its car at as many positions across one bay.
    /// Fingerprint: the regular count's noise fingerprint and the winner's sleeper positions
    /// (their bits), or the number of positions (not the family: the regular case of a count
    /// is shared by the families).
    PatternNoise {
        spec: &'a PatternSpec,
        n: usize,
        positions_m: Option<&'a [f64]>,
    },
}

impl Kind<'_> {
    /// The file's path below its line type's case folder.
    fn relative_path(&self) -> PathBuf {
        let label = |spec: &PatternSpec| crate::design::pattern::file_label(spec.family);
        match self {
            Kind::Count { n } => PathBuf::from(format!("{n:06}.json")),
            Kind::TimeDomain { case } => {
                Path::new("time_domain").join(format!("{:06}.json", case.sleepers))
            }
            Kind::Pattern { spec, n } => {
                Path::new("pattern").join(format!("{}-{n}.json", label(spec)))
            }
            Kind::PatternTimeDomain { spec, case, .. } => Path::new("time_domain").join(format!(
                "pattern-{}-{}.json",
                label(spec),
                case.sleepers
            )),
            Kind::Noise { n } => Path::new("noise").join(format!("{n:06}.json")),
            Kind::PatternNoise {
                spec,
                n,
                positions_m,
            } => {
                let which = if positions_m.is_some() {
                    "pattern"
                } else {
                    "regular"
                };
                Path::new("noise").join(format!("{which}-{}-{n}.json", label(spec)))
            }
        }
    }

    /// Identity of what the case depends on, for line type `line` of `s`: FNV-1a (64 bit)
    /// of the JSON of its parts ([`Kind`] names them).
    pub fn fingerprint(&self, s: &ResolvedStudy, line: usize) -> String {
        let json = match self {
            Kind::Count { .. } => {
                let lt = &s.line_types[line];
                match lt.envelope.certify {
                    // a left-out `certify`: also the tolerance in force (its default is the
                    // certified search), so a case of the grid search is not taken for it
                    None => {
                        let tol = lt.envelope.certify_tolerance(&s.model);
                        serde_json::to_string(&(&s.model, lt, tol))
                    }
                    Some(_) => serde_json::to_string(&(&s.model, lt)),
                }
            }
            Kind::TimeDomain { case } => {
                let settings = s.verify_time_domain.clone().map(|mut t| {
                    t.top = 0;
                    t
                });
                let count = Kind::Count { n: case.sleepers }.fingerprint(s, line);
                serde_json::to_string(&(count, case, settings, TIME_DOMAIN_METHOD))
            }
            Kind::Pattern { spec, n } => {
                let count = Kind::Count { n: *n }.fingerprint(s, line);
                serde_json::to_string(&(count, spec, n, PATTERN_CASE_VERSION))
            }
            Kind::PatternTimeDomain {
                case, positions_m, ..
            } => {
                let regular = Kind::TimeDomain { case }.fingerprint(s, line);
                let bits: Vec<u64> = positions_m.iter().map(|x| x.to_bits()).collect();
                serde_json::to_string(&(regular, bits))
            }
            Kind::Noise { n } => {
                let env = &s.line_types[line].envelope;
                serde_json::to_string(&(&s.model, n, &s.noise, env, NOISE_CASE_VERSION))
            }
            Kind::PatternNoise { n, positions_m, .. } => {
                let regular = Kind::Noise { n: *n }.fingerprint(s, line);
                match positions_m {
                    Some(xs) => {
                        let bits: Vec<u64> = xs.iter().map(|x| x.to_bits()).collect();
                        serde_json::to_string(&(regular, bits))
                    }
                    None => {
                        let count = s.line_types[line].envelope.track_positions;
                        serde_json::to_string(&(regular, "regular", count))
                    }
                }
            }
        };
        fnv1a_hex(&json.unwrap_or_default())
    }
}

/// A cached case file: serialisable, and carrying the fingerprint it was computed for.
pub trait Cached: Serialize + DeserializeOwned {
    fn fingerprint(&self) -> &str;
}

impl Cached for CaseResult {
    fn fingerprint(&self) -> &str {
        &self.fingerprint
    }
}

impl Cached for TimeDomainCaseFile {
    fn fingerprint(&self) -> &str {
        &self.fingerprint
    }
}

impl Cached for NoiseCaseFile {
    fn fingerprint(&self) -> &str {
        &self.fingerprint
    }
}

impl Cached for PatternCaseFile {
    fn fingerprint(&self) -> &str {
        &self.fingerprint
    }
}

/// A case found in a folder: its parsed value and its file's bytes.
pub struct Found<T> {
    pub result: T,
    pub bytes: Vec<u8>,
}

/// A count's case found in a folder.
pub type FoundCase = Found<CaseResult>;

/// `<out>/<study>`.
pub fn study_dir(out: &Path, s: &ResolvedStudy) -> PathBuf {
    out.join(&s.name)
}

/// The case files of one study under one output folder.
#[derive(Clone, Copy)]
pub struct Store<'a> {
    pub out: &'a Path,
    pub study: &'a ResolvedStudy,
}

impl<'a> Store<'a> {
    pub fn new(out: &'a Path, study: &'a ResolvedStudy) -> Self {
        Self { out, study }
    }

    /// `<out>/<study>/cases/<line type>/<kind's file>`.
    pub fn path(&self, line: usize, kind: Kind) -> PathBuf {
        study_dir(self.out, self.study)
            .join("cases")
            .join(&self.study.line_types[line].name)
            .join(kind.relative_path())
    }

    /// The case from its file, if present, readable and of this very case (its fingerprint
    /// matches), with the file's bytes.
    pub fn find<T: Cached>(&self, line: usize, kind: Kind) -> Option<Found<T>> {
        let bytes = std::fs::read(self.path(line, kind)).ok()?;
        let result: T = serde_json::from_slice(&bytes).ok()?;
        (result.fingerprint() == kind.fingerprint(self.study, line))
            .then_some(Found { result, bytes })
    }

    /// The case from its file, as [`Store::find`], without the bytes.
    pub fn load<T: Cached>(&self, line: usize, kind: Kind) -> Option<T> {
        self.find(line, kind).map(|f| f.result)
    }

    /// Write the case atomically (pretty JSON and a final newline); returns the bytes.
    pub fn save<T: Cached>(&self, line: usize, kind: Kind, value: &T) -> Result<Vec<u8>> {
        let bytes = case_json(value);
        self.write(line, kind, &bytes)?;
        Ok(bytes)
    }

    /// Write a case's bytes atomically, unless the file already holds exactly them.
    pub fn write(&self, line: usize, kind: Kind, bytes: &[u8]) -> Result<()> {
        let p = self.path(line, kind);
        if std::fs::read(&p).ok().as_deref() == Some(bytes) {
            return Ok(());
        }
        write_atomic(&p, bytes).map_err(|e| io_err("writing", &p, e))
    }
}

/// A case file's bytes: pretty JSON and a final newline (deterministic).
pub fn case_json<T: Serialize>(c: &T) -> Vec<u8> {
    let mut v = serde_json::to_vec_pretty(c).unwrap_or_default();
    v.push(b'\n');
    v
}

/// Case `n` of line type `li` from the first folder of `dirs` that has it (of this study).
pub fn find_case(s: &ResolvedStudy, li: usize, n: usize, dirs: &[PathBuf]) -> Option<FoundCase> {
    dirs.iter()
        .find_map(|d| Store::new(d, s).find(li, Kind::Count { n }))
}

/// Every case of a study from the first folder that has it, or `None` if any is missing.
pub fn gather(s: &ResolvedStudy, dirs: &[PathBuf]) -> Option<Vec<Vec<FoundCase>>> {
    s.line_types
        .iter()
        .enumerate()
        .map(|(li, l)| {
            l.counts
                .iter()
                .map(|&n| find_case(s, li, n, dirs))
                .collect::<Option<Vec<_>>>()
        })
        .collect()
}

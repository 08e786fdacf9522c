//! [`parse_study`]: TOML text → [`StudySpec`], validated. The typed parse is strict
//! (`deny_unknown_fields`); the checks here read the same text as a plain table for what the
//! typed parse cannot see (array lengths, keys that would do nothing, unknown keys inside
//! free tables), so every refusal names the key the file gives.

use crate::design::objective::Envelope;
use crate::error::InvalidInput;

use super::search::PATTERN_KEYS;
use super::{inv, ResolvedStudy, StudyError, StudySpec, TIME_DOMAIN_KEYS, VERIFY_KEYS};

/// Parse and validate a study's TOML text.
pub fn parse_study(text: &str) -> Result<StudySpec, StudyError> {
    // the same text as a plain table: which keys the file itself gives
    let raw = toml::from_str::<toml::Table>(text).unwrap_or_default();
    known_verify_keys(&raw)?;
    known_pattern_keys(&raw)?;
    let mut spec: StudySpec =
        toml::from_str(text).map_err(|e| StudyError::Parse(one_line(&e, text)))?;
    exact_lengths(&raw, &spec)?;
    layout_fixes_count(&mut spec, &raw);
    idle_envelope_keys(&raw, &spec)?;
    spec.model.validate()?;
    crate::design::robust::validate_model(&spec.model).map_err(crate::error::Error::from)?;
    one_damping_per_element(&raw)?;
    spec.envelope
        .validate(&spec.model, "envelope.")
        .map_err(crate::error::Error::from)?;
    spec.search.validate().map_err(crate::error::Error::from)?;
    spec.noise_settings()?;
    // every line type must resolve too
    let resolved = spec.resolve("study")?;
    idle_position_keys(&raw, &spec, &resolved)?;
    Ok(spec)
}

/// Every array of the file holds exactly as many elements as the study keeps: the typed
/// parse reads a fixed-length array (`band_hz`, `sleepers`, `spacing_m`,
/// `spacing_bounds_m`, …) or a table written as an array element by element and drops what
/// is left over, so the file's arrays are compared with the parsed study's, key by key (the
/// parsed study serialised: each fixed-length array holds its length, each list what the
/// file gave). A longer or shorter array is refused naming its key, and so is an array
/// where a table is expected. Model keys are named without `model.`, as
/// [`Model::validate`] names them.
fn exact_lengths(raw: &toml::Table, spec: &StudySpec) -> Result<(), StudyError> {
    let Ok(serde_json::Value::Object(parsed)) = serde_json::to_value(spec) else {
        return Ok(()); // nothing to compare with (cannot happen for a parsed study)
    };
    same_shape_table(raw, &parsed, "").map_err(inv)
}

fn same_shape_table(
    raw: &toml::Table,
    parsed: &serde_json::Map<String, serde_json::Value>,
    path: &str,
) -> Result<(), InvalidInput> {
    for (k, v) in raw {
        if let Some(p) = parsed.get(k) {
            let field = match path {
                "" | "model" => k.clone(),
                _ => format!("{path}.{k}"),
            };
            same_shape(v, p, &field)?;
        }
    }
    Ok(())
}

fn same_shape(
    raw: &toml::Value,
    parsed: &serde_json::Value,
    path: &str,
) -> Result<(), InvalidInput> {
    use serde_json::Value as J;
    let shown = || {
        let t = raw.to_string();
        if t.chars().count() > 80 {
            format!("{}…", t.chars().take(80).collect::<String>())
        } else {
            t
        }
    };
    match (raw, parsed) {
        (toml::Value::Table(t), J::Object(o)) => same_shape_table(t, o, path),
        (toml::Value::Array(a), J::Array(p)) => {
            if a.len() != p.len() {
                return Err(InvalidInput::new(
                    path,
                    format!(
                        "must hold exactly {} element{} (an array of {} would lose the rest)",
                        p.len(),
                        if p.len() == 1 { "" } else { "s" },
                        a.len()
                    ),
                    shown(),
                ));
            }
            for (i, (x, y)) in a.iter().zip(p).enumerate() {
                same_shape(x, y, &format!("{path}[{i}]"))?;
            }
            Ok(())
        }
        (toml::Value::Array(_), J::Object(_)) => Err(InvalidInput::new(
            path,
            "must be a table of named keys, not an array",
            shown(),
        )),
        _ => Ok(()),
    }
}

/// The `[envelope]` keys of the tolerance samples and of the car positions along the track
/// act only where those are used; a key given where it would change nothing is refused,
/// naming it (`envelope.<key>`, `line_types[i].envelope.<key>`):
///
/// - `seed`, `sample_stat` need a construction tolerance (`layout.tolerance` or
///   `layout.perturbation`): without one there are no samples (and `samples` is refused by
///   [`Envelope::validate`]);
/// - `track_positions`, `track_span_m` need a track whose objective puts the car along the
///   track: tolerance samples, explicit `layout.positions_m` that are not the regular layout,
///   or `[[search.pattern]]` entries ([`crate::design::robust::uses_track_positions`]).
fn idle_envelope_keys(raw: &toml::Table, spec: &StudySpec) -> Result<(), StudyError> {
    let sampled = crate::design::robust::has_samples(&spec.model);
    let along = !spec.search.pattern.is_empty()
        || crate::design::robust::uses_track_positions(&spec.model, &spec.envelope);
    let check = |prefix: &str, t: &toml::Table| -> Result<(), StudyError> {
        for (k, v) in t {
            let rule = match k.as_str() {
                // (`samples` itself: `Envelope::validate`, after its range rule)
                "seed" | "sample_stat" if !sampled => {
                    "does nothing without a construction tolerance (layout.tolerance or \
                     layout.perturbation): there are no samples; give a tolerance or drop the key"
                }
                "track_positions" | "track_span_m" if !along => {
                    "does nothing here: the car is placed along the track only with tolerance \
                     samples, explicit layout.positions_m that are not the regular layout, or \
                     [[search.pattern]]; drop the key (envelope.positions sets the positions \
                     across one bay)"
                }
                // the results carry the settings the noise statistic read (so they read
                // back); a study gives them in `[noise]`
                "noise" => {
                    "is not a key of the envelope: the noise statistic reads the study's \
                     [noise] table"
                }
                _ => continue,
            };
            return Err(inv(InvalidInput::new(format!("{prefix}{k}"), rule, v)));
        }
        Ok(())
    };
    if let Some(t) = raw.get("envelope").and_then(|v| v.as_table()) {
        check("envelope.", t)?;
    }
    if let Some(list) = raw.get("line_types").and_then(|v| v.as_array()) {
        for (i, lt) in list.iter().enumerate() {
            if let Some(t) = lt.get("envelope").and_then(|v| v.as_table()) {
                check(&format!("line_types[{i}].envelope."), t)?;
            }
        }
    }
    Ok(())
}

/// The position-envelope keys act only where their positions are used; a key given where it
/// would change nothing is refused, naming it:
///
/// - `positions` (across one bay) is not used where every design places the car along the
///   track (tolerance samples: the nominal and the samples alike; explicit `positions_m`
///   off the regular layout), [`crate::design::robust::uses_track_positions`];
/// - `track_span_m` spreads `track_positions`: with one position it changes nothing;
/// - `position_stat` combines positions: it needs more than one (`positions` across a bay
///   where those are used, `track_positions` along the track, which `[[search.pattern]]`
///   uses too).
///
/// A study-level `[envelope]` key acts if it acts for one line type (a line type inherits
/// it); a line type's key, if it acts for that line type.
fn idle_position_keys(
    raw: &toml::Table,
    spec: &StudySpec,
    resolved: &ResolvedStudy,
) -> Result<(), StudyError> {
    let patterns = !spec.search.pattern.is_empty();
    let bay_used = |e: &Envelope| !crate::design::robust::uses_track_positions(&spec.model, e);
    let several = |e: &Envelope| {
        let along = !bay_used(e) || patterns;
        (bay_used(e) && e.positions > 1) || (along && e.track_positions > 1)
    };
    let check = |prefix: &str, t: &toml::Table, envs: &[&Envelope]| -> Result<(), StudyError> {
        for (k, v) in t {
            let rule = match k.as_str() {
                "positions" if !envs.iter().any(|e| bay_used(e)) => {
                    "does nothing here: every design places the car along the track (tolerance \
                     samples, the nominal with them, or explicit layout.positions_m off the \
                     regular layout), so track_positions sets the positions; drop the key"
                }
                "track_span_m" if envs.iter().all(|e| e.track_positions == 1) => {
                    "does nothing with track_positions = 1 (the one position is the nominal \
                     place whatever the span); drop the key or give more track_positions"
                }
                "position_stat" if !envs.iter().any(|e| several(e)) => {
                    "does nothing with a single car position: it combines several (positions \
                     across a bay, or track_positions along the track); drop the key or give \
                     more positions"
                }
                // the results carry the settings the noise statistic read (so they read
                // back); a study gives them in `[noise]`
                "noise" => {
                    "is not a key of the envelope: the noise statistic reads the study's \
                     [noise] table"
                }
                _ => continue,
            };
            return Err(inv(InvalidInput::new(format!("{prefix}{k}"), rule, v)));
        }
        Ok(())
    };
    let all: Vec<&Envelope> = resolved.line_types.iter().map(|l| &l.envelope).collect();
    if let Some(t) = raw.get("envelope").and_then(|v| v.as_table()) {
        check("envelope.", t, &all)?;
    }
    if let Some(list) = raw.get("line_types").and_then(|v| v.as_array()) {
        for (i, lt) in list.iter().enumerate() {
            if let (Some(t), Some(e)) = (lt.get("envelope").and_then(|v| v.as_table()), all.get(i))
            {
                check(&format!("line_types[{i}].envelope."), t, &[e])?;
            }
        }
    }
    Ok(())
}

/// `[verify]` and `[verify] time_domain` take only their own keys: an unknown one is an
/// [`InvalidInput`] naming `verify.<key>` or `verify.time_domain.<key>` (the typed parse
/// would refuse it too, as a parse error).
fn known_verify_keys(raw: &toml::Table) -> Result<(), StudyError> {
    let Some(verify) = raw.get("verify").and_then(|v| v.as_table()) else {
        return Ok(());
    };
    let unknown = |prefix: &str, known: &[&str], t: &toml::Table| -> Result<(), StudyError> {
        match t.iter().find(|(k, _)| !known.contains(&k.as_str())) {
            None => Ok(()),
            Some((k, v)) => Err(inv(InvalidInput::new(
                format!("{prefix}{k}"),
                format!(
                    "is not a key of [{}] (keys: {})",
                    prefix.trim_end_matches('.'),
                    known.join(", ")
                ),
                v,
            ))),
        }
    };
    unknown("verify.", &VERIFY_KEYS, verify)?;
    if let Some(td) = verify.get("time_domain").and_then(|v| v.as_table()) {
        unknown("verify.time_domain.", &TIME_DOMAIN_KEYS, td)?;
    }
    Ok(())
}

/// `[[search.pattern]]` entries take only their own keys: an unknown one is an
/// [`InvalidInput`] naming `search.pattern[i].<key>`.
fn known_pattern_keys(raw: &toml::Table) -> Result<(), StudyError> {
    let Some(p) = raw
        .get("search")
        .and_then(|v| v.as_table())
        .and_then(|t| t.get("pattern"))
    else {
        return Ok(());
    };
    let Some(list) = p.as_array() else {
        return Err(inv(InvalidInput::new(
            "search.pattern",
            "must be an array of tables ([[search.pattern]])",
            p,
        )));
    };
    for (i, e) in list.iter().enumerate() {
        let Some(t) = e.as_table() else {
            return Err(inv(InvalidInput::new(
                format!("search.pattern[{i}]"),
                "must be a table",
                e,
            )));
        };
        if let Some((k, v)) = t.iter().find(|(k, _)| !PATTERN_KEYS.contains(&k.as_str())) {
            return Err(inv(InvalidInput::new(
                format!("search.pattern[{i}].{k}"),
                format!(
                    "is not a key of [[search.pattern]] (keys: {})",
                    PATTERN_KEYS.join(", ")
                ),
                v,
            )));
        }
    }
    Ok(())
}

/// Explicit sleeper positions (`layout.positions_m`) fix the count N: the keys that only say
/// which counts to compute default to it — `layout.sleepers` to the number of positions,
/// `[search] sleepers` to `[N, N]` and `[figures] sleepers` to `[N]` — when the file does not
/// give them. A key the file gives is kept, so an explicit contradiction is still an error
/// (from [`Layout::validate`](crate::physics::model::Layout::validate) or
/// [`StudySpec::resolve`]).
fn layout_fixes_count(spec: &mut StudySpec, raw: &toml::Table) {
    let Some(xs) = &spec.model.layout.positions_m else {
        return;
    };
    let given = |path: &[&str]| -> bool {
        let mut t = raw;
        for (i, k) in path.iter().enumerate() {
            match t.get(*k) {
                Some(toml::Value::Table(next)) if i + 1 < path.len() => t = next,
                Some(_) if i + 1 == path.len() => return true,
                _ => return false,
            }
        }
        false
    };
    if !given(&["model", "layout", "sleepers"]) {
        spec.model.layout.sleepers = xs.len();
    }
    let n = spec.model.layout.sleepers;
    if !given(&["search", "sleepers"]) {
        spec.search.sleepers = [n, n];
    }
    if !given(&["figures", "sleepers"]) {
        spec.figures.sleepers = vec![n];
    }
}

/// A spring's damping is a dashpot or a loss factor, never both: a loss factor replaces the
/// dashpot ([`crate::physics::model::SupportLayer`]), so a file that sets both for one
/// element with a non-zero dashpot sets a value that does nothing. Refused, naming the inert
/// key; a layer needs one of the two.
fn one_damping_per_element(raw: &toml::Table) -> Result<(), StudyError> {
    let table = |t: &toml::Table, k: &str| -> Option<toml::Table> {
        t.get(k).and_then(|v| v.as_table()).cloned()
    };
    let Some(support) = table(raw, "model").and_then(|m| table(&m, "support")) else {
        return Ok(());
    };
    let Some(layer) = table(&support, "layer") else {
        // no second layer: the pad's dashpot is the only damping key
        return Ok(());
    };
    if !layer.contains_key("damping_n_s_per_m") && !layer.contains_key("loss_factor") {
        return Err(StudyError::Invalid(
            InvalidInput::new(
                "support.layer.damping_n_s_per_m",
                "is required unless support.layer.loss_factor is given (the layer's damping: \
                 a dashpot or a loss factor)",
                "neither",
            )
            .into(),
        ));
    }
    for (dashpot_in, dashpot, loss) in [
        (&support, "support.pad_damping_n_s_per_m", "pad_loss_factor"),
        (&layer, "support.layer.damping_n_s_per_m", "loss_factor"),
    ] {
        let key = dashpot.rsplit('.').next().unwrap_or(dashpot);
        // a zero dashpot beside the loss factor says the same thing twice; a non-zero one
        // is a value that does nothing
        let nonzero =
            |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64)) != Some(0.0);
        if let (Some(c), Some(eta)) = (dashpot_in.get(key).filter(|v| nonzero(v)), layer.get(loss))
        {
            return Err(StudyError::Invalid(
                InvalidInput::new(
                    dashpot,
                    format!(
                        "is not used when support.layer.{loss} is given (a loss factor replaces \
                         the dashpot; {loss} = {eta}): give one of them"
                    ),
                    c,
                )
                .into(),
            ));
        }
    }
    Ok(())
}

/// The toml crate's error as one line: where (line, column, and the offending line of the
/// file, which names the key and shows the given value) and what.
fn one_line(e: &toml::de::Error, text: &str) -> String {
    let msg = e.message().trim().replace('\n', " ");
    match e.span() {
        Some(span) if text.is_char_boundary(span.start.min(text.len())) => {
            let start = span.start.min(text.len());
            let line_no = text[..start].matches('\n').count() + 1;
            let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
            let col = text[line_start..start].chars().count() + 1;
            let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
            let src: String = text[line_start..line_end]
                .trim()
                .chars()
                .take(120)
                .collect();
            format!("line {line_no}, column {col} (`{src}`): {msg}")
        }
        _ => msg,
    }
}

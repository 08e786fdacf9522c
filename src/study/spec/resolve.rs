//! [`StudySpec::resolve`]: a parsed study file → [`ResolvedStudy`], every default filled in
//! and every rule checked that needs more than one table (line types over the study's
//! envelope and counts, patterns, structure, figures, the time-domain verification).
//! A refusal names the field as it appears in the study file.

use serde::Deserialize;

use crate::design::objective::Envelope;
use crate::design::pattern::PatternFamily;
use crate::design::search::DesignVariable;
use crate::design::structure::StructureSettings;
use crate::design::verify_td::TimeDomainSettings;
use crate::error::InvalidInput;

use super::resolved::{check_name, reachable_counts, widened};
use super::{
    inv, DecayRequirement, FigureSpec, LineType, ResolvedLineType, ResolvedStudy, SearchSpec,
    StudyError, StudySpec, MAX_SLEEPERS,
};

impl StudySpec {
    /// Fill in every default and validate; `fallback_name` (e.g. the file stem) names a study
    /// without `name`.
    pub fn resolve(&self, fallback_name: &str) -> Result<ResolvedStudy, StudyError> {
        let name = self
            .name
            .clone()
            .unwrap_or_else(|| fallback_name.to_string());
        check_name(
            "name".to_string(),
            "must be 1–64 letters, digits, '-' or '_' (it names the report folder)",
            &name,
        )?;
        let mut lines: Vec<ResolvedLineType> = Vec::new();
        for (i, lt) in self.line_type_specs().iter().enumerate() {
            let line = self.resolve_line(i, lt, &lines)?;
            lines.push(line);
        }
        let figures = self.resolve_figures()?;
        let extend_max = self.search.extend_by();
        self.check_patterns_reach(&lines, extend_max)?;
        if let Some(td) = &self.verify.time_domain {
            for l in &lines {
                self.check_time_domain(td, l, extend_max)?;
            }
        }
        Ok(ResolvedStudy {
            name,
            model: self.model.clone(),
            line_types: lines,
            refine: self.search.refine.clone(),
            top: self.search.top,
            max_iters: self.search.max_iters,
            figures,
            verify_time_domain: self.verify.time_domain.clone(),
            patterns: self.search.pattern.clone(),
            extend_max,
            noise: self.noise_settings()?,
        })
    }

    /// The study's line types as given, or the one line type `all` over the study's
    /// `[envelope]` and `[search] sleepers` when it gives none.
    fn line_type_specs(&self) -> Vec<LineType> {
        if self.line_types.is_empty() {
            vec![LineType {
                name: "all".into(),
                description: "the study's envelope".into(),
                ..LineType::default()
            }]
        } else {
            self.line_types.clone()
        }
    }

    /// Line type `i` resolved: its name (valid, unique among the `done` ones), envelope,
    /// counts (and those `[search] extend` may reach), response, decay requirement, cost,
    /// margin, acceptable level and structure, each checked.
    fn resolve_line(
        &self,
        i: usize,
        lt: &LineType,
        done: &[ResolvedLineType],
    ) -> Result<ResolvedLineType, StudyError> {
        let p = format!("line_types[{i}]");
        check_name(
            format!("{p}.name"),
            "must be 1–64 letters, digits, '-' or '_'",
            &lt.name,
        )?;
        if done.iter().any(|l| l.name == lt.name) {
            return Err(inv(InvalidInput::new(
                format!("{p}.name"),
                "must be unique",
                format!("'{}'", lt.name),
            )));
        }
        let envelope = self.line_envelope(&p, lt)?;
        let counts = self.line_counts(&p, lt)?;
        self.check_counts(&p, &counts)?;
        self.check_extended_counts(&p, &counts)?;
        self.check_response(&p, lt, &envelope, &counts)?;
        if lt.decay.is_some() {
            check_decay_band(&p, &lt.decay, envelope.band_hz)?;
        }
        if let Some(DecayRequirement::MinMean { min_db_per_m }) = &lt.decay {
            crate::error::positive(&format!("{p}.decay.min_db_per_m"), *min_db_per_m)
                .map_err(inv)?;
        }
        if let Some(c) = lt.cost_per_sleeper {
            crate::error::positive(&format!("{p}.cost_per_sleeper"), c).map_err(inv)?;
        }
        let margin = line_margin(&p, lt, envelope.statistic)?;
        if let Some(a) = lt.acceptable {
            if envelope.statistic.is_db() {
                if !a.is_finite() {
                    return Err(inv(InvalidInput::new(
                        format!("{p}.acceptable"),
                        "must be a finite level, dB(A) re 1 pW (the statistic is sound_power_a)",
                        a,
                    )));
                }
            } else {
                crate::error::positive(&format!("{p}.acceptable"), a).map_err(inv)?;
            }
        }
        let structure = self.line_structure(&p, lt)?;
        Ok(ResolvedLineType {
            name: lt.name.clone(),
            description: lt.description.clone(),
            envelope,
            counts,
            decay: lt.decay.clone(),
            cost_per_sleeper: lt.cost_per_sleeper,
            margin,
            acceptable: lt.acceptable,
            structure,
            widened_from: None,
        })
    }

    /// With `[search] extend`, every count the widening may reach beyond `counts` (line type
    /// `p`) keeps the count rules too (the error names `search.extend_max`); explicit
    /// positions, which fix the count, are refused beside it.
    fn check_extended_counts(&self, p: &str, counts: &[usize]) -> Result<(), StudyError> {
        let Some(k) = self.search.extend_by() else {
            return Ok(());
        };
        if let Some(xs) = &self.model.layout.positions_m {
            return Err(inv(InvalidInput::new(
                "search.extend",
                "cannot widen the count that model.layout.positions_m fixes (drop extend or the positions)",
                format!("true ({} explicit positions)", xs.len()),
            )));
        }
        let reach = reachable_counts(counts, Some(k));
        for &n in reach.iter().filter(|n| !counts.contains(n)) {
            self.check_counts(p, &[n]).map_err(|e| match e {
                StudyError::Invalid(crate::error::Error::Invalid(e)) => inv(widened(e, k, p, n)),
                other => other,
            })?;
        }
        Ok(())
    }

    /// The pattern entries at every line type's counts, and with `[search] extend` at every
    /// count the widening may reach (the pattern searches there too).
    fn check_patterns_reach(
        &self,
        lines: &[ResolvedLineType],
        extend_max: Option<usize>,
    ) -> Result<(), StudyError> {
        self.check_patterns(lines)?;
        let Some(k) = extend_max else {
            return Ok(());
        };
        let wide: Vec<ResolvedLineType> = lines
            .iter()
            .map(|l| ResolvedLineType {
                counts: reachable_counts(&l.counts, Some(k)),
                ..l.clone()
            })
            .collect();
        self.check_patterns(&wide).map_err(|e| match e {
            StudyError::Invalid(crate::error::Error::Invalid(e)) => {
                inv(widened(e, k, "a line type", 0))
            }
            other => other,
        })
    }

    /// `[verify] time_domain` on line type `l`: its settings keep their rules and every case
    /// can be planned at the line type's counts, and with `[search] extend` at the counts the
    /// widening may reach (the error then names `search.extend_max`).
    fn check_time_domain(
        &self,
        td: &TimeDomainSettings,
        l: &ResolvedLineType,
        extend_max: Option<usize>,
    ) -> Result<(), StudyError> {
        let at_line = |e: InvalidInput| {
            inv(InvalidInput::new(
                e.field,
                format!("{} (line type '{}')", e.rule, l.name),
                e.given,
            ))
        };
        let p = "verify.time_domain.";
        if l.envelope.statistic.is_noise() {
            // the moving car's check compares PSD statistics of the rail (MODEL.md §8)
            return Err(at_line(InvalidInput::new(
                "verify.time_domain",
                "is not derived for the noise statistic sound_power_a (the time-domain check \
                 compares a statistic of the rail PSD); drop [verify] time_domain or take a \
                 PSD statistic",
                "sound_power_a",
            )));
        }
        td.validate(&self.model, &l.counts, &l.envelope, p)
            .map_err(at_line)?;
        crate::design::verify_td::check_plannable(&self.model, &l.counts, &l.envelope, td, p)
            .map_err(at_line)?;
        if let Some(k) = extend_max {
            let reach = reachable_counts(&l.counts, Some(k));
            let at_reach =
                |e: InvalidInput| inv(widened(e, k, &format!("line type '{}'", l.name), reach[0]));
            td.validate(&self.model, &reach, &l.envelope, p)
                .map_err(at_reach)?;
            crate::design::verify_td::check_plannable(&self.model, &reach, &l.envelope, td, p)
                .map_err(at_reach)?;
        }
        Ok(())
    }

    /// `[[search.pattern]]`: every entry's family parses, no family twice, explicit counts
    /// are given and, with every count an entry may search (its `counts`, or by default
    /// every count of the line type, since the best ones are known only after the ranking),
    /// its settings keep the rules of [`PatternSpec::validate`]; patterns set the sleeper
    /// positions, so explicit `layout.positions_m` are refused beside them.
    fn check_patterns(&self, lines: &[ResolvedLineType]) -> Result<(), StudyError> {
        let entries = &self.search.pattern;
        if entries.is_empty() {
            return Ok(());
        }
        if let Some(p) = &self.model.layout.positions_m {
            return Err(inv(InvalidInput::new(
                "search.pattern",
                "cannot be combined with model.layout.positions_m (the pattern sets the positions)",
                format!("{} explicit positions", p.len()),
            )));
        }
        let l = self.model.layout.length_m;
        for (i, e) in entries.iter().enumerate() {
            let family = e.family(i).map_err(inv)?;
            if let Some(j) = entries[..i]
                .iter()
                .position(|o| PatternFamily::parse("", &o.family).ok() == Some(family))
            {
                return Err(inv(InvalidInput::new(
                    format!("search.pattern[{i}].family"),
                    format!("must differ from search.pattern[{j}].family (one case file per family and count)"),
                    format!("'{}'", e.family),
                )));
            }
            if let Some(c) = &e.counts {
                if c.is_empty() {
                    return Err(inv(InvalidInput::new(
                        format!("search.pattern[{i}].counts"),
                        "must hold at least one count (leave the key out for the top counts)",
                        "[]",
                    )));
                }
                if let Some((j, &n)) = c.iter().enumerate().find(|&(j, n)| c[..j].contains(n)) {
                    return Err(inv(InvalidInput::new(
                        format!("search.pattern[{i}].counts"),
                        format!(
                            "must not repeat a count (counts[{j}] = {n} again: one case file \
                             per family and count)"
                        ),
                        format!("{c:?}"),
                    )));
                }
                if let Some(&n) = c.iter().find(|&&n| n > MAX_SLEEPERS) {
                    return Err(inv(InvalidInput::new(
                        format!("search.pattern[{i}].counts"),
                        format!("every count must be at most {MAX_SLEEPERS}"),
                        n,
                    )));
                }
            }
            for line in lines {
                let counts = e.counts.clone().unwrap_or_else(|| line.counts.clone());
                for &n in &counts {
                    let spec = e.spec(i, n, l).map_err(inv)?;
                    // what the case needs beyond its settings (decay positions, tolerance
                    // against the smallest bay, car positions), before any case is run
                    crate::design::pattern::check_case(&self.model, &line.envelope, &spec, n)
                        .map_err(|err| {
                            let field = match err.field.as_str() {
                                "sleepers" => format!("search.pattern[{i}].counts"),
                                "search_under" => format!("search.pattern[{i}].search_under"),
                                f => f.to_string(),
                            };
                            inv(InvalidInput::new(
                                field,
                                format!(
                                    "{} (search.pattern[{i}] {} at N = {n}, line type '{}')",
                                    err.rule,
                                    spec.family.label(),
                                    line.name
                                ),
                                err.given,
                            ))
                        })?;
                }
            }
        }
        Ok(())
    }

    /// The structural settings of a line type: the study's `[structure]` with the line type's
    /// keys on top (the `limits` table key by key too), validated; `None` when neither gives
    /// one. What the check needs of the rest of the study is checked where it runs
    /// ([`ResolvedStudy::check_structure`]).
    fn line_structure(
        &self,
        p: &str,
        lt: &LineType,
    ) -> Result<Option<StructureSettings>, StudyError> {
        let (base, field) = match (&self.structure, &lt.structure) {
            (None, None) => return Ok(None),
            (Some(b), None) => (b.clone(), "structure".to_string()),
            (b, Some(over)) => {
                let mut base = b.clone().unwrap_or_default();
                for (k, v) in over {
                    match (base.get_mut(k), v) {
                        (Some(toml::Value::Table(bt)), toml::Value::Table(ot)) if k == "limits" => {
                            for (lk, lv) in ot {
                                bt.insert(lk.clone(), lv.clone());
                            }
                        }
                        _ => {
                            base.insert(k.clone(), v.clone());
                        }
                    }
                }
                (base, format!("{p}.structure"))
            }
        };
        let settings = StructureSettings::deserialize(base)
            .map_err(|e| StudyError::Parse(format!("{field}: {}", e.message().trim())))?;
        settings.validate(&format!("{field}.")).map_err(inv)?;
        Ok(Some(settings))
    }

    /// The study's `[noise]` settings, checked (`noise: …` names a key of the wrong type or
    /// unknown, `noise.<key>` a value that breaks a rule); `None` without the table.
    pub fn noise_settings(
        &self,
    ) -> Result<Option<crate::physics::noise::NoiseSettings>, StudyError> {
        let Some(t) = &self.noise else {
            return Ok(None);
        };
        let settings = crate::physics::noise::NoiseSettings::deserialize_from(t)
            .map_err(|e| StudyError::Parse(format!("noise: {e}")))?;
        settings.validate("noise.").map_err(inv)?;
        Ok(Some(settings))
    }

    /// The envelope of a line type: the study's, with the line type's keys on top, key by
    /// key so that an error names the key that broke it; validated against the model.
    fn line_envelope(&self, p: &str, lt: &LineType) -> Result<Envelope, StudyError> {
        // envelope: the study's, with the line type's keys on top
        let mut envelope = match &lt.envelope {
            None => self.envelope.clone(),
            Some(over) => {
                let mut base = toml::Table::try_from(&self.envelope)
                    .map_err(|e| StudyError::Parse(format!("{p}.envelope: {e}")))?;
                // key by key, so an error names the key that broke it
                for (k, v) in over {
                    base.insert(k.clone(), v.clone());
                    Envelope::deserialize(base.clone()).map_err(|e| {
                        StudyError::Parse(format!(
                            "{p}.envelope.{k}: {} (given {v})",
                            e.message().trim()
                        ))
                    })?;
                }
                Envelope::deserialize(base).map_err(|e| {
                    StudyError::Parse(format!("{p}.envelope: {}", e.message().trim()))
                })?
            }
        };
        // the noise statistic reads `[noise]` (its defaults without the table)
        if envelope.statistic.is_noise() {
            envelope.noise = Some(self.noise_settings()?.unwrap_or_default());
        }
        envelope
            .validate(&self.model, &format!("{p}.envelope."))
            .map_err(inv)?;
        Ok(envelope)
    }

    /// The counts a line type compares: its `sleepers` range, its `spacing_m` range (the
    /// whole counts whose `L/N` lies inside), or the study's `[search] sleepers`.
    fn line_counts(&self, p: &str, lt: &LineType) -> Result<Vec<usize>, StudyError> {
        let l = self.model.layout.length_m;
        let counts: Vec<usize> = match (lt.sleepers, lt.spacing_m) {
            (Some(_), Some(_)) => {
                return Err(inv(InvalidInput::new(
                    format!("{p}.spacing_m"),
                    "give either sleepers or spacing_m, not both",
                    "both",
                )))
            }
            (_, Some([a0, a1])) => {
                if !(a0.is_finite() && a0 > 0.0 && a1.is_finite() && a1 > a0) {
                    return Err(inv(InvalidInput::new(
                        format!("{p}.spacing_m"),
                        "must be [min, max] m with 0 < min < max",
                        format!("[{a0}, {a1}]"),
                    )));
                }
                if a1 > l / 2.0 {
                    return Err(inv(InvalidInput::new(
                        format!("{p}.spacing_m[1]"),
                        format!("must be at most half the rail length ({} m)", l / 2.0),
                        a1,
                    )));
                }
                let lo = (l / a1).ceil().max(2.0);
                let hi = (l / a0).floor();
                if hi > MAX_SLEEPERS as f64 {
                    return Err(inv(InvalidInput::new(
                    format!("{p}.spacing_m[0]"),
                    format!(
                        "gives up to {hi:e} sleepers on the {l} m rail, more than the layout limit {MAX_SLEEPERS}"
                    ),
                    a0,
                )));
                }
                if hi - lo >= 10_000.0 {
                    return Err(inv(InvalidInput::new(
                        format!("{p}.spacing_m"),
                        "must span at most 10000 sleeper counts on this rail",
                        format!("[{a0}, {a1}]"),
                    )));
                }
                let c: Vec<usize> = (lo as usize..=hi as usize).collect();
                if c.is_empty() {
                    return Err(inv(InvalidInput::new(
                        format!("{p}.spacing_m"),
                        "holds no whole sleeper count on this rail",
                        format!("[{a0}, {a1}]"),
                    )));
                }
                c
            }
            (Some(r), None) => {
                let sp = SearchSpec {
                    sleepers: r,
                    ..SearchSpec::default()
                };
                sp.validate().map_err(|e| {
                    inv(InvalidInput::new(
                        e.field.replace("search.", &format!("{p}.")),
                        e.rule.replace("search.", &format!("{p}.")),
                        e.given,
                    ))
                })?;
                sp.counts()
            }
            (None, None) => self.search.counts(),
        };
        Ok(counts)
    }

    /// Every swept count must make a valid layout (the layout limit, explicit positions,
    /// tolerances) and leave the rail longer than the car for a spacing refinement.
    fn check_counts(&self, p: &str, counts: &[usize]) -> Result<(), StudyError> {
        if let Some(&max) = counts.last() {
            if max > MAX_SLEEPERS {
                return Err(inv(InvalidInput::new(
                    format!("{p}.sleepers[1]"),
                    format!("must be at most {MAX_SLEEPERS} (the layout limit)"),
                    max,
                )));
            }
        }
        if let Some(xs) = &self.model.layout.positions_m {
            let n = self.model.layout.sleepers;
            if counts != [n] {
                return Err(inv(InvalidInput::new(
                "layout.positions_m",
                format!(
                    "fixes the sleeper count at N = {n} ({} positions), but {p} sweeps {}..{}: give that line type sleepers = [{n}, {n}] or drop positions_m",
                    xs.len(),
                    counts.first().copied().unwrap_or(0),
                    counts.last().copied().unwrap_or(0)
                ),
                format!("{} positions", xs.len()),
            )));
            }
        } else {
            // every swept count must make a valid layout (e.g. the tolerances)
            for &n in counts {
                let mut lay = self.model.layout.clone();
                lay.sleepers = n;
                lay.validate().map_err(|e| {
                    inv(InvalidInput::new(
                        e.field,
                        format!("{} (at the swept count N = {n} of {p})", e.rule),
                        e.given,
                    ))
                })?;
            }
        }
        let spacing_min = self.search.refine.iter().find_map(|v| match v {
            DesignVariable::Spacing { min, .. } => Some(*min),
            _ => None,
        });
        crate::design::robust::check_tolerance_counts(&self.model, counts, spacing_min, p)
            .map_err(inv)?;
        let pad_loss = self
            .model
            .support
            .layer
            .as_ref()
            .and_then(|l| l.pad_loss_factor);
        for (k, var) in self.search.refine.iter().enumerate() {
            if let (DesignVariable::PadDamping { .. }, Some(eta)) = (var, pad_loss) {
                return Err(inv(InvalidInput::new(
                    format!("search.refine[{k}].variable"),
                    format!(
                        "pad_damping does nothing when support.layer.pad_loss_factor is \
                         given ({eta}): the loss factor replaces the dashpot"
                    ),
                    "pad_damping",
                )));
            }
            if let DesignVariable::Spacing { min, .. } = var {
                let n0 = counts.first().copied().unwrap_or(2) as f64;
                let span = 2.0
                    * (self.model.vehicle.bogie_half_distance_m
                        + self.model.vehicle.wheelbase_half_m);
                if min * n0 <= span {
                    return Err(inv(InvalidInput::new(
                    format!("search.refine[{k}].min"),
                    format!(
                        "spacing × the smallest count of {p} ({n0}) must give a rail longer than the vehicle's wheelset span ({span} m)"
                    ),
                    min,
                )));
                }
            }
        }
        if counts.len() > 10_000 {
            return Err(inv(InvalidInput::new(
                format!("{p}.sleepers"),
                "must name at most 10000 counts",
                counts.len(),
            )));
        }
        Ok(())
    }

    /// The line type's objective can be computed and means something: the track is damped,
    /// the irregularity excites the band at every speed, and the decay checks' geometry fits
    /// on the rail. Checked here, before any case runs. (The grid rule,
    /// [`crate::design::objective::check_grid`], needs track solves: `sleeper run`, `sweep`
    /// and `optimise` check it before their first case; commands that compute no objective
    /// do not need it.)
    fn check_response(
        &self,
        p: &str,
        lt: &LineType,
        envelope: &Envelope,
        counts: &[usize],
    ) -> Result<(), StudyError> {
        self.model.require_damping().map_err(inv)?;
        crate::design::objective::check_input_in_band(&self.model, envelope).map_err(inv)?;
        let _ = (p, lt, counts);
        Ok(())
    }

    /// The figure settings, checked, with the figure load filled in.
    fn resolve_figures(&self) -> Result<FigureSpec, StudyError> {
        let f = &self.figures;
        for (i, &n) in f.sleepers.iter().enumerate() {
            if n < 2 {
                return Err(inv(InvalidInput::new(
                    format!("figures.sleepers[{i}]"),
                    "must be at least 2",
                    n,
                )));
            }
            if n > MAX_SLEEPERS {
                return Err(inv(InvalidInput::new(
                    format!("figures.sleepers[{i}]"),
                    format!("must be at most {MAX_SLEEPERS} (the layout limit)"),
                    n,
                )));
            }
        }
        if self.model.layout.positions_m.is_some() {
            let n = self.model.layout.sleepers;
            if f.sleepers.iter().any(|&k| k != n) {
                return Err(inv(InvalidInput::new(
                    "figures.sleepers",
                    format!("must all be {n} when layout.positions_m fixes the count"),
                    format!("{:?}", f.sleepers),
                )));
            }
        }
        crate::error::positive("figures.speed_kmh", f.speed_kmh).map_err(inv)?;
        let mut figures = f.clone();
        let load = match &f.load {
            Some(name) => self
                .model
                .load(name)
                .map_err(|e| inv(InvalidInput::new("figures.load", e.rule, e.given)))?
                .name
                .clone(),
            None => self
                .model
                .loads
                .0
                .first()
                .map(|l| l.name.clone())
                .unwrap_or_default(),
        };
        figures.load = Some(load);
        Ok(figures)
    }
}

/// A decay requirement needs a one-third-octave band to check inside the objective band
/// (EN 15461 bands, [`crate::design::decay::NOMINAL_THIRD_OCTAVE_HZ`]); for the TSI curve, a
/// band where the curve sets a limit. No band to check is refused, never a pass.
/// The line type's margin in its statistic's terms: `margin` (a fraction, default
/// [`super::DEFAULT_MARGIN`]) for a linear statistic, `margin_db` (dB, default
/// [`super::DEFAULT_MARGIN_DB`]) for a dB statistic; the other key is refused, naming it,
/// rather than read in the wrong unit.
fn line_margin(
    p: &str,
    lt: &LineType,
    stat: crate::design::objective::Statistic,
) -> Result<f64, StudyError> {
    let (key, other, given, default) = if stat.is_db() {
        ("margin_db", "margin", lt.margin, super::DEFAULT_MARGIN_DB)
    } else {
        ("margin", "margin_db", lt.margin_db, super::DEFAULT_MARGIN)
    };
    if let Some(x) = given {
        let rule = if stat.is_db() {
            format!(
                "is a fraction of a linear statistic, and the statistic {} is a level in dB: \
                 give {p}.{key} (dB) instead",
                stat.cli_name()
            )
        } else {
            format!(
                "is a margin in dB, for a dB statistic (sound-power-a) only; the statistic {} \
                 takes {p}.{key} (a fraction)",
                stat.cli_name()
            )
        };
        return Err(inv(InvalidInput::new(format!("{p}.{other}"), rule, x)));
    }
    let m = if stat.is_db() {
        lt.margin_db
    } else {
        lt.margin
    }
    .unwrap_or(default);
    crate::error::non_negative(&format!("{p}.{key}"), m).map_err(inv)?;
    Ok(m)
}

fn check_decay_band(
    p: &str,
    decay: &Option<DecayRequirement>,
    [lo, hi]: [f64; 2],
) -> Result<(), StudyError> {
    use crate::design::decay::{NOMINAL_THIRD_OCTAVE_HZ, TSI_VERTICAL_LIMIT_DB_PER_M};
    let inside = |c: f64| c >= lo * 0.999 && c <= hi * 1.001;
    let ok = match decay {
        None => true,
        Some(DecayRequirement::MinMean { .. }) => {
            NOMINAL_THIRD_OCTAVE_HZ.iter().any(|&c| inside(c))
        }
        Some(DecayRequirement::Tsi {}) => {
            TSI_VERTICAL_LIMIT_DB_PER_M.iter().any(|&(c, _)| inside(c))
        }
    };
    if ok {
        return Ok(());
    }
    Err(inv(InvalidInput::new(
        format!("{p}.decay"),
        format!(
            "needs a one-third-octave band centre{} inside the objective band {lo}–{hi} Hz \
             (no band to check is not a pass): widen the band or drop the requirement",
            if matches!(decay, Some(DecayRequirement::Tsi {})) {
                " where the TSI curve sets a limit (250 Hz – 5 kHz)"
            } else {
                " (100 Hz – 5 kHz)"
            }
        ),
        format!("band {lo}–{hi} Hz"),
    )))
}

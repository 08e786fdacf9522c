//! The checks a finished ranking asks for beyond the decay rates, as one value: the
//! time-domain check of the ranking, the pattern searches, the moving car on the pattern
//! winners and the noise cases ([`Checks`]). The batch computes (or reads) them from the cases the analysis
//! plans ([`super::time_domain_cases`], [`super::pattern_cases`],
//! [`super::pattern_time_domain_cases`]); [`attach_checks`] puts them into the results once.

use crate::design::pattern::PatternCase;
use crate::design::verify_td::TimeDomainCheck;
use crate::study::results::StudyResults;

use crate::study::results::NoiseCase;

use super::noise::attach_noise;
use super::patterns::{attach_pattern_time_domain, attach_patterns};
use super::time_domain::attach_time_domain;

/// The computed checks of a finished study, each tagged with its line type index.
#[derive(Debug, Clone, Default)]
pub struct Checks {
    /// The time-domain check of the ranking: `(line type, check)`, any order.
    pub time_domain: Vec<(usize, TimeDomainCheck)>,
    /// The pattern searches: `(line type, case)`, in [`super::pattern_cases`] order.
    pub patterns: Vec<(usize, PatternCase)>,
    /// The moving car on the pattern winners: `(line type, index in its patterns, regular
    /// layout's check, winner's check)`.
    pub pattern_time_domain: Vec<(usize, usize, TimeDomainCheck, TimeDomainCheck)>,
    /// The noise cases of the top counts: `(line type, case)`, in [`super::noise_cases`]
    /// order.
    pub noise: Vec<(usize, NoiseCase)>,
    /// The pattern winners against their regular layout: `(line type, index in its
    /// patterns, regular layout, winner)`.
    pub pattern_noise: Vec<(usize, usize, NoiseCase, NoiseCase)>,
}

/// Put every check into the results: the pattern cases (with their verdicts), the
/// time-domain summary of each line type, the pattern winners' time-domain gains and the
/// noise section. Pure.
pub fn attach_checks(r: &mut StudyResults, checks: Checks) {
    attach_time_domain(r, checks.time_domain);
    attach_patterns(r, checks.patterns);
    attach_pattern_time_domain(r, checks.pattern_time_domain);
    attach_noise(r, checks.noise, checks.pattern_noise);
}

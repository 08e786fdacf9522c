//! The command line's words: the clap types of `sleeper` and of each subcommand's flags
//! (names, defaults and help texts are a contract), and [`Lazy`], which declares a
//! subcommand's flags only when that subcommand is parsed.
//!
//! Invariant: nothing here checks a value beyond its type; the checks are the library's
//! ([`crate::api`]), so a flag and the request field it fills are refused alike.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser, Debug)]
#[command(
    name = "sleeper",
    version,
    about = "Sleeper spacing from vehicle–track coupled dynamics (SI units; speeds in km/h)",
    long_about = "Frequency-domain vertical vehicle–track coupled model: a 10-DOF metro car \
(half vehicle) on a rail on discrete sleeper supports, linearised Hertz contact, track \
irregularity PSD in, rail displacement PSD out. Defaults follow the paper's Table 1 and \
shared/MODEL.md: 50 m simply supported rail, sleepers at (i-1/2)L/N, Sato roughness A=4.15e-8."
)]
pub struct Cli {
    /// With no command: `sleeper run` on the built-in default study.
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Track receptance α(at, from) in m/N over a frequency grid → CSV on stdout:
    /// frequency_hz,re_m_per_n,im_m_per_n,abs_m_per_n
    #[command(allow_negative_numbers = true)]
    Receptance(Lazy<ReceptanceArgs>),
    /// Rail displacement PSD at the observation point → CSV on stdout:
    /// frequency_hz,psd_m2_per_hz
    #[command(allow_negative_numbers = true)]
    Psd(Lazy<PsdArgs>),
    /// Sweep sleeper counts: worst-case objective over the speed, load (and position)
    /// envelope, ranked → CSV on stdout starting with
    /// sleepers,spacing_m,worst_peak_m2_per_hz,peak_frequency_hz,worst_speed_kmh,worst_load,rank
    #[command(allow_negative_numbers = true)]
    Sweep(Lazy<SweepArgs>),
    /// EN 15461 track decay rate per one-third-octave band (100–5000 Hz) against the
    /// EN ISO 3095 / TSI limit → CSV on stdout: band_hz,decay_db_per_m,limit_db_per_m
    #[command(allow_negative_numbers = true)]
    Decay(Lazy<DecayArgs>),
    /// Sweep, rank, refine the best counts (study `[search] refine`) and verify the ranking
    /// with decay rates → Markdown (or --json) on stdout.
    #[command(allow_negative_numbers = true, visible_alias = "optimize")]
    Optimise(Lazy<OptimiseArgs>),
    /// Run study files in batch (default: the built-in study) and write their reports to
    /// `<out>/<study>/`: report.md, figures/*.svg, tables/*.csv, results.json,
    /// study.resolved.json. Finished cases are kept: a killed run started again does only the
    /// rest.
    Run(Lazy<RunArgs>),
    /// Combine shard folders of `sleeper run --shard` into exactly what one run gives.
    Merge(Lazy<MergeArgs>),
    /// Time-domain moving train (Zhai's method, Hertz contact) → CSV on stdout:
    /// frequency_hz,psd_m2_per_hz,fd_psd_m2_per_hz; --out DIR for time histories and lines.
    #[command(allow_negative_numbers = true)]
    Simulate(Lazy<SimulateArgs>),
    /// Structural check of one design (MODEL.md §11): static and design rail seat load,
    /// ballast pressure, rail bending stress and deflection against the study's limits → CSV
    /// on stdout: quantity,unit,static,design,limit,utilisation,at_m
    #[command(allow_negative_numbers = true)]
    Structure(Lazy<StructureArgs>),
    /// Sound power of one rail and its sleepers per one-third-octave band (MODEL.md §10) →
    /// CSV on stdout: band_hz,rail_velocity_integral_m3_per_s2,rail_velocity_m2_per_s2,
    /// decay_db_per_m,sigma_rail,rail_lw_db,rail_lw_decay_db,sleeper_lw_db,total_lw_db,
    /// total_lwa_db
    #[command(allow_negative_numbers = true)]
    Noise(Lazy<NoiseArgs>),
}

/// A subcommand's arguments, declared to clap only when that subcommand is the one parsed
/// (or its help is shown): [`clap::Command::defer`]. Building every subcommand's arguments
/// for every call was about 0.25e6 instructions of clap's 0.37e6, of the 1.23e6 of a
/// 2-frequency `receptance` run; the parsed result, help texts and errors are clap's own
/// either way.
#[derive(Debug)]
pub struct Lazy<T>(pub T);

impl<T> std::ops::Deref for Lazy<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T: Args> Args for Lazy<T> {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        cmd.defer(|c| keep_about(c, T::augment_args))
    }
    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        cmd.defer(|c| keep_about(c, T::augment_args_for_update))
    }
    fn group_id() -> Option<clap::Id> {
        T::group_id()
    }
}

/// `augment` on `cmd`, keeping the subcommand's own description: the arguments struct's
/// doc comment sets one too, which the subcommand's overrode when it was applied first.
fn keep_about(cmd: clap::Command, augment: fn(clap::Command) -> clap::Command) -> clap::Command {
    let about = cmd.get_about().cloned();
    let long_about = cmd.get_long_about().cloned();
    let cmd = augment(cmd);
    let cmd = match about {
        Some(a) => cmd.about(a),
        None => cmd.about(clap::builder::Resettable::Reset),
    };
    match long_about {
        Some(a) => cmd.long_about(a),
        None => cmd.long_about(clap::builder::Resettable::Reset),
    }
}

impl<T: clap::FromArgMatches> clap::FromArgMatches for Lazy<T> {
    fn from_arg_matches(m: &clap::ArgMatches) -> Result<Self, clap::Error> {
        T::from_arg_matches(m).map(Lazy)
    }
    fn from_arg_matches_mut(m: &mut clap::ArgMatches) -> Result<Self, clap::Error> {
        T::from_arg_matches_mut(m).map(Lazy)
    }
    fn update_from_arg_matches(&mut self, m: &clap::ArgMatches) -> Result<(), clap::Error> {
        self.0.update_from_arg_matches(m)
    }
    fn update_from_arg_matches_mut(&mut self, m: &mut clap::ArgMatches) -> Result<(), clap::Error> {
        self.0.update_from_arg_matches_mut(m)
    }
}

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Study files (TOML). None: the built-in default study (paper parameters, depot, urban
    /// and suburban line types).
    #[arg(value_name = "STUDY")]
    pub studies: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "reports")]
    pub out: PathBuf,
    /// Run one shard of the cases: K/N with 0 ≤ K < N (e.g. $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT
    /// with --array=0-(N-1)). Reports are written only when every case of a study is present.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Study files (TOML), as given to `run`. None: the built-in default study.
    #[arg(value_name = "STUDY")]
    pub studies: Vec<PathBuf>,
    /// Shard output folders to gather cases from (repeatable).
    #[arg(long = "from", value_name = "DIR", required = true)]
    pub from: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "reports")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum StatisticArg {
    /// Peak of the displacement PSD, m²/Hz (the paper's index).
    Peak,
    /// rms displacement over the band, m.
    BandRms,
    /// Peak of the velocity PSD.
    VelocityPeak,
    /// Peak of the acceleration PSD.
    AccelerationPeak,
    /// Largest one-third-octave band mean square, m².
    ThirdOctaveMax,
    /// The worst A-weighted sound power of rail and sleepers, dB(A) re 1 pW (the study's
    /// `[noise]`).
    SoundPowerA,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum PositionStatArg {
    Worst,
    Mean,
}

/// The envelope flags shared by `sweep` and `optimise`. A flag left out keeps the study's
/// `[envelope]` value (or the paper default).
#[derive(Args, Debug, Clone)]
pub struct EnvelopeArgs {
    /// Study file (TOML) overriding any model parameter.
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// Speeds, km/h: FROM..TO:STEP (inclusive) or a comma list. Default 5..80:5.
    #[arg(long, value_name = "RANGE")]
    pub speeds: Option<String>,
    /// Load cases, comma separated. Default: every load case of the study (AW0–AW3).
    #[arg(long, value_name = "LIST")]
    pub loads: Option<String>,
    /// Positions of vehicle + observation point across one bay (1 = paper's fixed
    /// geometry). Default 1.
    #[arg(long, value_name = "N")]
    pub positions: Option<usize>,
    /// Combine positions by their worst or their mean. Default worst.
    #[arg(long = "position-stat", value_enum)]
    pub position_stat: Option<PositionStatArg>,
    /// Car positions along the track, used instead of `--positions` when the study's explicit
    /// `layout.positions_m` are not the regular layout (a track that is not periodic) or the
    /// study states a tolerance (the nominal and the samples alike). Default 16. Refused
    /// where the car is not placed along the track.
    #[arg(long = "track-positions", value_name = "N")]
    pub track_positions: Option<usize>,
    /// Stretch of track those positions cover, m: evenly over [−M/2, +M/2] around the nominal
    /// car position, both ends included. Default 10 (shortened on a rail too short for it).
    /// Refused where the car is not placed along the track.
    #[arg(long = "track-span", value_name = "M")]
    pub track_span: Option<f64>,
    /// Frequency band, Hz: LO..HI. Default 500..2000.
    #[arg(long, value_name = "RANGE")]
    pub band: Option<String>,
    /// Frequency grid step, Hz. Default 1.
    #[arg(long, value_name = "F")]
    pub df: Option<f64>,
    /// Objective statistic. Default peak.
    #[arg(long, value_enum)]
    pub statistic: Option<StatisticArg>,
    /// Skip the Brent refinement of peak frequency and worst speed (grid values only).
    #[arg(long = "no-refine")]
    pub no_refine: bool,
    /// Certified worst case over the continuous speed range: the relative gap at which the
    /// global search over speed stops, 0 or 0.001..=1 (0: the grid speeds with the local
    /// polish only, no bound). Default the study's `[envelope] certify` (0.01 where a bound is
    /// derived, 0 elsewhere). Refused where no
    /// bound is derived (band statistics, `--no-refine`, spectra other than Sato, FRA,
    /// German and their sums).
    #[arg(long, value_name = "TOL")]
    pub certify: Option<f64>,
    /// Take the envelope and the counts of this `[[line_types]]` entry of the study (the
    /// flags above still override it). Default: the study's `[envelope]` and
    /// `[search] sleepers`.
    #[arg(long = "line-type", value_name = "NAME")]
    pub line_type: Option<String>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Construction-tolerance samples per count (the study's `[model.layout.tolerance]`):
    /// the objective becomes `--sample-stat` over them. Default the study's
    /// `[envelope] samples` (32 when the study states a tolerance). Needs a tolerance in the
    /// study (refused otherwise).
    #[arg(long, value_name = "S")]
    pub samples: Option<usize>,
    /// Seed of the tolerance samples (common random numbers across counts), on `sweep` and
    /// `optimise` alike. Default the study's `[envelope] seed` (1). Needs a tolerance in the
    /// study (refused otherwise).
    #[arg(long, value_name = "K")]
    pub seed: Option<u64>,
    /// Statistic over the tolerance samples. Default the study's (mean). Needs a tolerance
    /// in the study (refused otherwise).
    #[arg(long = "sample-stat", value_enum)]
    pub sample_stat: Option<SampleStatArg>,
    /// Fleet envelope: vehicles, comma separated (`[[model.vehicles]]` names or the presets
    /// metro-a, metro-b); the objective is the worst over them. Default the study's
    /// `[envelope] vehicles` (none: the model's own car).
    #[arg(long, value_name = "LIST")]
    pub vehicles: Option<String>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum SampleStatArg {
    Mean,
    P90,
    Worst,
}

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Sleeper counts: FROM..TO (inclusive) or a comma list. Default 70..95 (or the study's
    /// `[search] sleepers`).
    #[arg(long, value_name = "RANGE")]
    pub sleepers: Option<String>,
    #[command(flatten)]
    pub envelope: EnvelopeArgs,
}

#[derive(Args, Debug)]
pub struct DecayArgs {
    /// Study file (TOML) overriding any model parameter.
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// Number of sleepers N (≥ 2).
    #[arg(long, value_name = "N")]
    pub sleepers: usize,
    /// Response positions at multiples of the spacing from the excitation (EN 15461: 29).
    #[arg(long, value_name = "N", default_value_t = crate::api::decay::DEFAULT_POSITIONS)]
    pub positions: usize,
    /// Run on a rail of this length (same spacing and support) instead of the model's, m.
    #[arg(long = "rail-length", value_name = "M")]
    pub rail_length: Option<f64>,
    /// Worker threads for the frequencies (default: all cores). Output does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Args, Debug)]
pub struct OptimiseArgs {
    /// Sleeper counts: FROM..TO or a comma list. Default: the study's `[search] sleepers`
    /// (70..95).
    #[arg(long, value_name = "RANGE")]
    pub sleepers: Option<String>,
    /// How many of the best counts to refine. Default: the study's `[search] top` (3).
    #[arg(long, value_name = "K")]
    pub top: Option<usize>,
    /// Print JSON instead of Markdown.
    #[arg(long)]
    pub json: bool,
    /// Search a non-uniform spacing pattern at one count (`--sleepers N`) instead of sweeping
    /// counts: alternating (bays a(1-r), a(1+r)), cell:K (a repeated cell of K <= 8 bays
    /// summing to K*a; cell:1 is the uniform layout itself, nothing searched) or random or
    /// random:M (best of M seeded layouts, default 16). Reports the best pattern against the
    /// uniform layout of the same N.
    #[arg(long, value_name = "FAMILY")]
    pub pattern: Option<String>,
    /// With --pattern: bounds on every bay, m: LO..HI. Default a = L/N +- 20 %.
    #[arg(long = "spacing-bounds", value_name = "LO..HI")]
    pub spacing_bounds: Option<String>,
    /// With --pattern: construction resolution, m (bays are a + k*h, integer k), at least
    /// 0.0001 (0.1 mm). Default 0.005.
    #[arg(long, value_name = "M")]
    pub resolution: Option<f64>,
    /// With --pattern alternating or cell:K (K >= 2): starts of the multi-start search (Brent
    /// sub-intervals, Nelder-Mead starts). Default 4.
    #[arg(long, value_name = "S")]
    pub starts: Option<usize>,
    /// With --pattern cell:K (K >= 2) or random: seed of the seeded starts and random
    /// layouts (the study's `[[search.pattern]] seed`). Default 1. `--seed` is the tolerance
    /// samples' seed, as on `sweep`.
    #[arg(long = "pattern-seed", value_name = "K")]
    pub pattern_seed: Option<u64>,
    /// With --pattern: what the search evaluates each layout on (the study's
    /// `[[search.pattern]] search_under`): `samples` (the tolerance samples, the same for
    /// every layout), `nominal`, or `auto` (samples when the study has them). Default auto.
    #[arg(long = "pattern-search", value_name = "UNDER")]
    pub pattern_search: Option<String>,
    /// With --pattern: write the best layout as CSV sleeper,position_m,spacing_m (spacing to
    /// the next sleeper; for the last sleeper the end bay x_1 + L - x_N), atomically.
    #[arg(long = "positions-out", value_name = "FILE")]
    pub positions_out: Option<PathBuf>,
    #[command(flatten)]
    pub envelope: EnvelopeArgs,
}

#[derive(Args, Debug, Clone)]
pub struct Common {
    /// Study file (TOML) overriding any model parameter; default: the paper's parameters.
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// Number of sleepers N on the rail (≥ 2); spacing a = L/N (L = 50 m by default).
    #[arg(long, value_name = "N")]
    pub sleepers: usize,
    /// Lowest frequency, Hz.
    #[arg(long, value_name = "F", default_value_t = crate::api::frequency::DEFAULT_FMIN_HZ)]
    pub fmin: f64,
    /// Highest frequency, Hz (> fmin).
    #[arg(long, value_name = "F", default_value_t = crate::api::frequency::DEFAULT_FMAX_HZ)]
    pub fmax: f64,
    /// Frequency step, Hz (> 0).
    #[arg(long, value_name = "F", default_value_t = crate::api::frequency::DEFAULT_DF_HZ)]
    pub df: f64,
    /// Worker threads for the frequencies (default: all cores). Output does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Exact dynamic stiffness of the beam segments between nodes (default).
    Exact,
    /// The paper's modal superposition of simply supported sine modes.
    Modal,
}

#[derive(Args, Debug)]
pub struct ReceptanceArgs {
    #[command(flatten)]
    pub common: Common,
    /// Response point, m along the rail, in (0, L).
    #[arg(long, value_name = "X")]
    pub at: f64,
    /// Force point, m along the rail, in (0, L); default: --at (point receptance).
    #[arg(long, value_name = "X")]
    pub from: Option<f64>,
    /// Solution method.
    #[arg(long, value_enum, default_value_t = Method::Exact)]
    pub method: Method,
    /// Number of sine modes for --method modal (≥ 1); default 2N.
    #[arg(long, value_name = "M")]
    pub modes: Option<usize>,
}

#[derive(Args, Debug)]
pub struct PsdArgs {
    #[command(flatten)]
    pub common: Common,
    /// Vehicle speed, km/h (> 0).
    #[arg(long, value_name = "KMH")]
    pub speed: f64,
    /// Load case: AW0 (empty), AW1 (seated), AW2, AW3 (crush), or a name the study defines.
    #[arg(long, value_name = "NAME")]
    pub load: String,
    /// Observation point, m; default L/2 (paper setup).
    #[arg(long, value_name = "X")]
    pub at: Option<f64>,
    /// Carbody centre, m; default L/2 (paper setup). Every wheelset must be on the rail.
    #[arg(long = "vehicle-at", value_name = "X")]
    pub vehicle_at: Option<f64>,
}

/// `--vehicle`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum VehicleArg {
    /// The car stands, the irregularity moves (the frequency model's setting).
    Fixed,
    /// The car runs along the rail at the speed.
    Moving,
}

/// `--contact`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum ContactArg {
    /// Nonlinear Hertz `F = (δ/G)^{3/2}`, loss of contact allowed.
    Hertz,
    /// Linearised Hertz spring `K_H` about the static load.
    Linear,
}

/// `--observe`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, ValueEnum)]
pub enum ObserveArg {
    /// Moving with the car, at the model's offset from the carbody centre.
    Car,
    /// Fixed on the rail at the model's observation point.
    Rail,
}

/// Flags of `sleeper simulate` (a contract: names do not change). Units: SI, speed km/h.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Study file (TOML) overriding any model parameter; default: the paper's parameters.
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// Number of sleepers N on the rail (≥ 2); spacing a = L/N.
    #[arg(long, value_name = "N")]
    pub sleepers: usize,
    /// Speed, km/h (> 0).
    #[arg(long, value_name = "KMH")]
    pub speed: f64,
    /// Load case: AW0 (empty), AW1 (seated), AW2, AW3 (crush), or a name the study defines.
    #[arg(long, value_name = "NAME")]
    pub load: String,
    /// Setting: the car stands (fixed) or runs along the rail (moving).
    #[arg(long, value_enum, default_value_t = VehicleArg::Moving)]
    pub vehicle: VehicleArg,
    /// Contact law.
    #[arg(long, value_enum, default_value_t = ContactArg::Hertz)]
    pub contact: ContactArg,
    /// Observation point for --vehicle moving: moving with the car, or fixed on the rail.
    #[arg(long, value_enum, default_value_t = ObserveArg::Car)]
    pub observe: ObserveArg,
    /// Simulated time, s, including the 0.1 s lead-in (at most 30).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub duration: f64,
    /// Time step, s; default 0.8 × the stability limit of Zhai's method.
    #[arg(long, value_name = "S")]
    pub dt: Option<f64>,
    /// Rail modes M; default 3N (the sleeper-passing line k·V/a needs (2k+1)N).
    #[arg(long, value_name = "M")]
    pub modes: Option<usize>,
    /// Seed of the irregularity realisations.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub seed: u64,
    /// Number of realisations averaged (≥ 1).
    #[arg(long, value_name = "R", default_value_t = 1)]
    pub realisations: usize,
    /// Rail length L, m; default the study's (50 m).
    #[arg(long = "rail-length", value_name = "M")]
    pub rail_length: Option<f64>,
    /// Folder for time.csv, contact_psd.csv, lines.csv, summary.csv.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct StructureArgs {
    /// Study file (TOML): the model, the envelope's positions and `[structure]` (bearing
    /// area, section modulus, Eisenmann's factors, limits).
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// Number of sleepers N on the rail (≥ 2).
    #[arg(long, value_name = "N")]
    pub sleepers: usize,
    /// Load case: AW0 (empty) … AW3 (crush), or a name the study defines.
    #[arg(long, value_name = "NAME")]
    pub load: String,
    /// Speed of the design value, km/h (Eisenmann's factor: η = 1 up to 60 km/h,
    /// 1 + (V − 60)/140 above, to 200 km/h).
    #[arg(long, value_name = "KMH", default_value_t = crate::api::structure::DEFAULT_SPEED_KMH)]
    pub speed: f64,
}

#[derive(Args, Debug)]
pub struct NoiseArgs {
    /// Study file (TOML): the model, the envelope's band and grid step, and `[noise]`
    /// (radiation ratios, radiating width and area, band).
    #[arg(long, value_name = "FILE")]
    pub study: Option<PathBuf>,
    /// Number of sleepers N on the rail (≥ 2).
    #[arg(long, value_name = "N")]
    pub sleepers: usize,
    /// Vehicle speed, km/h (> 0).
    #[arg(long, value_name = "KMH")]
    pub speed: f64,
    /// Load case: AW0 (empty) … AW3 (crush), or a name the study defines.
    #[arg(long, value_name = "NAME")]
    pub load: String,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
}

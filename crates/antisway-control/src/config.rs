//! Serde description of a controller (the TOML files in `controllers/`) and the factory.
//!
//! One flat struct rather than a tagged enum: `kind` picks the law and every section
//! has the paper's values as defaults, so `kind = "fuzzy-pid"` alone is the paper's
//! controller, and a file only writes what it changes. Unknown fields are errors.
//! Units are SI (m, s, rad/s) except the PID gains, which are in the controller's own
//! units (`offset_scale`, `speed_scale`; default e in mm, ω in rad/s).
//!
//! ```toml
//! kind = "fuzzy-pid"
//! [pid]
//! kp = 0.3        # rad/s per mm
//! [fuzzy]
//! rules = "paper" # or "paper-classic-kd", or file = "my.fis"
//! ```
use alloc::boxed::Box;
use alloc::string::String;
use alloc::sync::Arc;
use serde::{Deserialize, Serialize};

use crate::adrc::{Adrc, AdrcSettings};
use crate::feedforward::{
    BalancePose, BalanceTable, FeedforwardFuzzyPid, FeedforwardSettings, TabulatedBalance,
};
use crate::fuzzy_pid::{FuzzyPid, FuzzyPidSettings, GainCorrection, GainSchedule};
use crate::hold::Hold;
use crate::pid::{AntiWindup, Pid, PidCore, PidGains, PidSettings, RateSource};
use crate::table::{CoveringTableSchedule, GainTable, TableSchedule};
use crate::{Controller, JointLimits};

/// Which control law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Hold θ1 (no anti-swing control).
    None,
    Pid,
    FuzzyPid,
    FeedforwardFuzzyPid,
    Adrc,
}

impl ControllerKind {
    pub const ALL: [ControllerKind; 5] = [
        ControllerKind::None,
        ControllerKind::Pid,
        ControllerKind::FuzzyPid,
        ControllerKind::FeedforwardFuzzyPid,
        ControllerKind::Adrc,
    ];
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::None => "none",
            ControllerKind::Pid => "pid",
            ControllerKind::FuzzyPid => "fuzzy-pid",
            ControllerKind::FeedforwardFuzzyPid => "feedforward-fuzzy-pid",
            ControllerKind::Adrc => "adrc",
        }
    }
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
    /// The sections of a controller file this kind's law reads; the others are ignored, so
    /// tuning a parameter outside them changes nothing. (`adrc` reads only
    /// `pid.target_offset` of the `pid` section, which is not a gain.)
    pub fn sections(self) -> &'static [&'static str] {
        match self {
            ControllerKind::None => &[],
            ControllerKind::Pid => &["pid"],
            ControllerKind::FuzzyPid => &["pid", "fuzzy"],
            ControllerKind::FeedforwardFuzzyPid => &["pid", "fuzzy", "feedforward"],
            ControllerKind::Adrc => &["adrc"],
        }
    }
    /// True when the law uses the PID gains `pid.kp`, `pid.ki`, `pid.kd` (for the fuzzy
    /// kinds, as the base gains the schedule corrects).
    pub fn uses_pid_gains(self) -> bool {
        self.sections().contains(&"pid")
    }
    /// True when the law uses a fuzzy gain schedule.
    pub fn needs_schedule(self) -> bool {
        matches!(
            self,
            ControllerKind::FuzzyPid | ControllerKind::FeedforwardFuzzyPid
        )
    }
}

/// A controller, fully described.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerConfig {
    pub kind: ControllerKind,
    /// Shown in tables and legends instead of the kind's name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    #[serde(default)]
    pub pid: PidConfig,
    #[serde(default)]
    pub fuzzy: FuzzyConfig,
    #[serde(default)]
    pub feedforward: FeedforwardConfig,
    #[serde(default)]
    pub adrc: AdrcConfig,
}

impl ControllerConfig {
    /// Whether the law reads the sensing chain's dδ/dt (`Measurement::body_offset_rate`,
    /// the scenario's `sensor.rate_filter_time` filters it): only a PID-family law with
    /// `pid.rate_source = "measured"` does.
    pub fn reads_sensor_rate(&self) -> bool {
        self.kind.uses_pid_gains() && self.pid.rate_source == RateSourceConfig::Measured
    }

    /// Whether the law reads `pid.tracking_time`: only back-calculation anti-windup does.
    pub fn reads_tracking_time(&self) -> bool {
        self.kind.uses_pid_gains() && self.pid.anti_windup == AntiWindupConfig::BackCalculation
    }

    /// The kind with every section at its defaults: the paper's for the paper's kinds, and
    /// for `feedforward-fuzzy-pid` the shipped `controllers/feedforward_fuzzy_pid.toml`
    /// (its derivative filter is slower, T_f = [`FEEDFORWARD_DERIVATIVE_FILTER_TIME`]).
    pub fn of_kind(kind: ControllerKind) -> Self {
        let mut pid = PidConfig::default();
        if kind == ControllerKind::FeedforwardFuzzyPid {
            pid.derivative_filter_time = FEEDFORWARD_DERIVATIVE_FILTER_TIME;
        }
        ControllerConfig {
            kind,
            label: None,
            pid,
            fuzzy: FuzzyConfig::default(),
            feedforward: FeedforwardConfig::default(),
            adrc: AdrcConfig::default(),
        }
    }
    /// The label if set, else the kind's name.
    pub fn display_name(&self) -> &str {
        self.label.as_deref().unwrap_or(self.kind.name())
    }
}

/// `[pid]`: gains and loop settings (also the base gains Kp0, Ki0, Kd0 of the fuzzy PID).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidConfig {
    /// rad/s per mm (default units).
    pub kp: f64,
    pub ki: f64,
    pub kd: f64,
    /// δ_target (m).
    pub target_offset: f64,
    /// Error units per metre (1000: mm).
    pub offset_scale: f64,
    /// rad/s per output unit (1: rad/s; 0.017453292519943295: deg/s).
    pub speed_scale: f64,
    /// ±1, the sign of ω for a positive output; must give negative feedback.
    pub direction: f64,
    /// s.
    pub derivative_filter_time: f64,
    /// "conditional-integration" or "back-calculation".
    pub anti_windup: AntiWindupConfig,
    /// s (back-calculation only).
    pub tracking_time: f64,
    pub bumpless_start: bool,
    /// "difference" or "measured".
    pub rate_source: RateSourceConfig,
}

/// Where ė comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RateSourceConfig {
    Difference,
    Measured,
}

/// Anti-windup method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AntiWindupConfig {
    ConditionalIntegration,
    BackCalculation,
}

/// The sign of ω for a positive controller output on the paper's robot with the
/// project's sign conventions (θ1 clockwise-positive, δ = −x of the box centre):
/// ∂δ/∂θ1 < 0 there — with the wheel sticking (≈ −l1 = −170 mm/rad) and along the
/// static balance (≈ −356 mm/rad) — and e = δ_target − δ, so direction = −1, i.e.
/// ω = −PID(e) = PID on δ. `tests/robot.rs` checks the sign against the robot model.
pub const PAPER_DIRECTION: f64 = -1.0;

impl Default for PidConfig {
    fn default() -> Self {
        let s = PidSettings::default();
        PidConfig {
            kp: PidGains::PAPER.kp,
            ki: PidGains::PAPER.ki,
            kd: PidGains::PAPER.kd,
            target_offset: s.target_offset,
            offset_scale: s.offset_scale,
            speed_scale: s.speed_scale,
            direction: PAPER_DIRECTION,
            derivative_filter_time: s.derivative_filter_time,
            anti_windup: AntiWindupConfig::ConditionalIntegration,
            tracking_time: s.tracking_time,
            bumpless_start: s.bumpless_start,
            rate_source: RateSourceConfig::Difference,
        }
    }
}

impl PidConfig {
    pub fn gains(&self) -> PidGains {
        PidGains {
            kp: self.kp,
            ki: self.ki,
            kd: self.kd,
        }
    }
    pub fn settings(&self) -> PidSettings {
        PidSettings {
            target_offset: self.target_offset,
            offset_scale: self.offset_scale,
            speed_scale: self.speed_scale,
            direction: self.direction,
            derivative_filter_time: self.derivative_filter_time,
            anti_windup: match self.anti_windup {
                AntiWindupConfig::ConditionalIntegration => AntiWindup::ConditionalIntegration,
                AntiWindupConfig::BackCalculation => AntiWindup::BackCalculation,
            },
            tracking_time: self.tracking_time,
            bumpless_start: self.bumpless_start,
            rate_source: match self.rate_source {
                RateSourceConfig::Difference => RateSource::Difference,
                RateSourceConfig::Measured => RateSource::Measured,
            },
        }
    }
}

/// `[fuzzy]`: the gain schedule. Read and written as [`FuzzyFile`], which refuses
/// `rules` beside `file` and a `file` that names no .fis or .fll file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FuzzyFile", into = "FuzzyFile")]
pub struct FuzzyConfig {
    /// Built-in rule base: "paper" (Tables 2–4 as printed) or "paper-classic-kd"
    /// (the classic ΔKd table in place of the printed copy of Table 2).
    pub rules: String,
    /// A .fis or .fll file instead of the built-in rules (path relative to the
    /// controller file); read by the caller, which has a file system.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    pub error_gain: f64,
    pub error_rate_gain: f64,
    /// mm (fuzzy-domain units).
    pub error_range: [f64; 2],
    /// mm/s.
    pub error_rate_range: [f64; 2],
    /// Multipliers on ΔKp, ΔKi, ΔKd.
    pub correction_gains: [f64; 3],
    /// Floor the scheduled gains at 0. Absent: off for `fuzzy-pid` (the paper's formula
    /// as written, under which Kd0 + ΔKd reaches −0.06), on for `feedforward-fuzzy-pid`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonnegative_gains: Option<bool>,
    /// Tabulate the gain schedule on `table_grid` × `table_grid` nodes over `error_range` ×
    /// `error_rate_range` when the controller is built, and interpolate it bilinearly at
    /// every step instead of evaluating the fuzzy engine (for boards without a double-precision
    /// FPU: docs/firmware.md). Absent: the exact engine. A sweep's `fuzzy_surface_grid`
    /// replaces it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_grid: Option<usize>,
}

impl Default for FuzzyConfig {
    fn default() -> Self {
        let s = FuzzyPidSettings::default();
        FuzzyConfig {
            rules: String::from("paper"),
            file: None,
            error_gain: s.error_gain,
            error_rate_gain: s.error_rate_gain,
            error_range: [s.error_range.0, s.error_range.1],
            error_rate_range: [s.error_rate_range.0, s.error_rate_range.1],
            correction_gains: [1.0, 1.0, 1.0],
            nonnegative_gains: None,
            table_grid: None,
        }
    }
}

/// `[fuzzy]` as written in a file: `rules` is absent unless written, so that one written
/// beside `file` is refused whatever its value (the file's rule base replaces the built-in
/// rules, and `rules = "paper"` beside a file was dropped without a word). A config with a
/// `file` is written without `rules`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FuzzyFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rules: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    pub error_gain: f64,
    pub error_rate_gain: f64,
    pub error_range: [f64; 2],
    pub error_rate_range: [f64; 2],
    pub correction_gains: [f64; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonnegative_gains: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_grid: Option<usize>,
}

impl Default for FuzzyFile {
    /// [`FuzzyConfig::default`] with `rules` not written.
    fn default() -> Self {
        let d = FuzzyConfig::default();
        FuzzyFile {
            rules: None,
            file: d.file,
            error_gain: d.error_gain,
            error_rate_gain: d.error_rate_gain,
            error_range: d.error_range,
            error_rate_range: d.error_rate_range,
            correction_gains: d.correction_gains,
            nonnegative_gains: d.nonnegative_gains,
            table_grid: d.table_grid,
        }
    }
}

impl From<FuzzyConfig> for FuzzyFile {
    fn from(c: FuzzyConfig) -> Self {
        FuzzyFile {
            rules: c.file.is_none().then_some(c.rules),
            file: c.file,
            error_gain: c.error_gain,
            error_rate_gain: c.error_rate_gain,
            error_range: c.error_range,
            error_rate_range: c.error_rate_range,
            correction_gains: c.correction_gains,
            nonnegative_gains: c.nonnegative_gains,
            table_grid: c.table_grid,
        }
    }
}

impl TryFrom<FuzzyFile> for FuzzyConfig {
    type Error = String;
    fn try_from(f: FuzzyFile) -> Result<Self, String> {
        if let Some(file) = &f.file {
            if f.rules.is_some() {
                return Err(String::from(
                    "`fuzzy.rules` and `fuzzy.file` are both given, but the file's rule base \
                     replaces the built-in rules; remove one",
                ));
            }
            check_fuzzy_file_name(file)?;
        }
        Ok(FuzzyConfig {
            rules: f.rules.unwrap_or_else(|| FuzzyConfig::default().rules),
            file: f.file,
            error_gain: f.error_gain,
            error_rate_gain: f.error_rate_gain,
            error_range: f.error_range,
            error_rate_range: f.error_rate_range,
            correction_gains: f.correction_gains,
            nonnegative_gains: f.nonnegative_gains,
            table_grid: f.table_grid,
        })
    }
}

/// `fuzzy.file` must name a .fis or .fll file (any case): an empty name read the controller
/// file's directory ("Is a directory"), and a name without the extension is refused by the
/// reader anyway, without naming the key.
fn check_fuzzy_file_name(file: &str) -> Result<(), String> {
    if file.trim().is_empty() {
        return Err(String::from(
            "`fuzzy.file` is empty: give the .fis or .fll file's name, relative to the \
             controller file",
        ));
    }
    let name = file.rsplit(['/', '\\']).next().unwrap_or(file);
    let format = name
        .rsplit_once('.')
        .filter(|(stem, _)| !stem.is_empty())
        .and_then(|(_, ext)| antisway_fuzzy::FileFormat::of_extension(ext));
    if format.is_none() {
        return Err(alloc::format!(
            "`fuzzy.file` = {file:?} does not name a .fis or .fll file: give the rule base's \
             file name (ending in .fis or .fll), relative to the controller file"
        ));
    }
    Ok(())
}

impl FuzzyConfig {
    pub fn settings(&self, base: PidGains, kind: ControllerKind) -> FuzzyPidSettings {
        FuzzyPidSettings {
            base_gains: base,
            error_gain: self.error_gain,
            error_rate_gain: self.error_rate_gain,
            error_range: (self.error_range[0], self.error_range[1]),
            error_rate_range: (self.error_rate_range[0], self.error_rate_range[1]),
            correction_gains: GainCorrection {
                kp: self.correction_gains[0],
                ki: self.correction_gains[1],
                kd: self.correction_gains[2],
            },
            nonnegative_gains: self
                .nonnegative_gains
                .unwrap_or(kind == ControllerKind::FeedforwardFuzzyPid),
        }
    }
}

/// T_f (s) of the feedforward controller's fuzzy-PID derivative filter, as shipped: with a
/// noisy angle sensor the paper-like 0.01 s lets the schedule's ec (and Kd up to 0.05)
/// turn noise into motion (the noise check of `antisway reproduce`).
pub const FEEDFORWARD_DERIVATIVE_FILTER_TIME: f64 = 0.05;

/// ω_o (rad/s) of the feedforward controller's disturbance observer, as shipped.
pub const DEFAULT_OBSERVER_BANDWIDTH: f64 = 100.0;

/// `[feedforward]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedforwardConfig {
    pub gain: f64,
    /// ω_o (rad/s) of the residual-disturbance observer; 0 = off.
    pub observer_bandwidth: f64,
    /// b0 = ∂δ/∂θ1 (m/rad) for the observer; absent → from the robot model.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_gain: Option<f64>,
    /// Tabulate the robot's inverse statics on this many evenly spaced rear-arm pitches over
    /// its range when the controller is built, and interpolate them at every step instead of
    /// solving them (for boards: docs/firmware.md). Absent: solved every step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub table_points: Option<usize>,
}

impl Default for FeedforwardConfig {
    fn default() -> Self {
        let s = FeedforwardSettings::default();
        FeedforwardConfig {
            gain: s.feedforward_gain,
            observer_bandwidth: DEFAULT_OBSERVER_BANDWIDTH,
            input_gain: None,
            table_points: None,
        }
    }
}

/// `[adrc]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdrcConfig {
    /// b0 = ∂δ/∂θ1 (m/rad); absent → computed from the robot model by the caller.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_gain: Option<f64>,
    /// rad/s.
    pub controller_bandwidth: f64,
    /// rad/s.
    pub observer_bandwidth: f64,
}

impl Default for AdrcConfig {
    fn default() -> Self {
        AdrcConfig {
            input_gain: None,
            controller_bandwidth: 40.0,
            observer_bandwidth: 160.0,
        }
    }
}

/// A controller description that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("`{field}`: {reason}")]
    Invalid {
        field: &'static str,
        reason: &'static str,
    },
    #[error("joint limits invalid: need max_speed > 0 and min_angle < max_angle, all finite")]
    Limits,
    #[error("sample period must be from 1e-9 to 1000 s (`SAMPLE_PERIOD_RANGE`)")]
    SamplePeriod,
    #[error("controller `{0}` needs a fuzzy gain schedule (built-in rules or a .fis/.fll file)")]
    MissingSchedule(&'static str),
    #[error("controller `{0}` needs the robot's inverse statics (a robot model)")]
    MissingBalance(&'static str),
    #[error("controller `adrc` needs `adrc.input_gain` (b0 = dδ/dθ1, m/rad) or a robot model to compute it")]
    MissingInputGain,
    /// A value written in a section the controller's kind does not read (see
    /// [`ControllerKind::sections`]): it would change nothing, so it is almost certainly a
    /// mistake (a gain tuned on the wrong controller, a kind changed), not a value to drop
    /// without a word. `key` is the first value there that differs from its default.
    #[error("`{key}`: controller kind `{kind}` does not read it, so it would change nothing ([{section}] is read by {readers}); remove it, or set `kind` to one that reads it")]
    UnusedSection {
        kind: &'static str,
        section: &'static str,
        key: &'static str,
        readers: &'static str,
    },
}

/// What the no_std factory cannot make by itself: the schedule (from a fuzzy engine),
/// the inverse statics (from a robot model) and b0.
#[derive(Default)]
pub struct BuildParts {
    pub schedule: Option<Box<dyn GainSchedule + Send>>,
    pub balance: Option<Box<dyn BalancePose + Send>>,
    /// b0 (m/rad) when the config leaves `adrc.input_gain` out.
    pub input_gain: Option<f64>,
}

/// What `fuzzy.table_grid` must be (the bounds of [`crate::table::MAX_GAIN_TABLE_POINTS`]; a
/// test checks the number).
pub const TABLE_GRID_RANGE: &str =
    "must be 2 to 4097 nodes per axis (e.g. 41: 41 × 41 × 3 f64 = 40 KB)";

/// What `feedforward.table_points` must be (the bounds of
/// [`crate::feedforward::BALANCE_TABLE_POINTS`], over a robot with a rear-pitch range; a test
/// checks the numbers).
pub const TABLE_POINTS_RANGE: &str =
    "must be 2 to 1048576 rear-arm pitches over the robot's range (e.g. 257: 6 KB)";

/// Why a value is refused: its key as written in the controller file (`section.key`) and the
/// reason.
pub(crate) type Refusal = (&'static str, &'static str);

/// Smallest and largest `pid.offset_scale`, `pid.speed_scale`, `fuzzy.error_gain` and
/// `fuzzy.error_rate_gain`. Every unit a user would write is far inside (δ in m … nm:
/// 1 … 1e9 per metre; ω in rad/s, deg/s, rpm, µrad/s: 1e-6 … 6.3), and so are the scales the
/// gains could otherwise not reach. Outside, the law's products of a scale with δ (1e-6 … 1 m),
/// with δ/dt and with the other scale run toward f64's underflow (a subnormal scale such as
/// 1e-320 made e or ω 0: control off, no fault, no message) or overflow.
pub const SCALE_RANGE: (f64, f64) = (1e-12, 1e12);

/// Smallest `adrc.controller_bandwidth` and `adrc.observer_bandwidth`, and smallest non-zero
/// `feedforward.observer_bandwidth` (rad/s): a time constant of 1000 s, longer than any run,
/// so nothing a loop would use is refused. Toward 0 (1e-320 was accepted) ω_o² underflows and
/// the observer stops following δ: control off without a fault.
pub const BANDWIDTH_MIN: f64 = 1e-3;

/// Smallest and largest |b0| (`adrc.input_gain`, `feedforward.input_gain`, m/rad), either
/// sign: an arm of a micrometre to a thousand kilometres (the paper robot's b0 is about
/// −0.17 m/rad). The laws divide by b0: at ±1e308 ω underflowed to 0 (control off, no fault),
/// near 0 it overflows.
pub const INPUT_GAIN_RANGE: (f64, f64) = (1e-6, 1e6);

/// Largest |`pid.kp`|, |`pid.ki`|, |`pid.kd`| (either sign, in the file's units). The
/// paper's are 0.3, 0.072 and 0.0005 with e in mm; with e in nm (`offset_scale` 1e9) they
/// would be a millionth of that, with ω in µrad/s a million times more, so 1e12 refuses no
/// gain a unit would make. Beyond it the law's products ran out of f64 (kp = 1e308 on a
/// 50 mm error: ω = inf), and the run went on with no valid command and no key named.
pub const GAIN_MAX: f64 = 1e12;

/// Smallest non-zero |`pid.kp`|, |`pid.ki`|, |`pid.kd`| (either sign, in the file's units): the
/// mirror of [`GAIN_MAX`] (the paper's smallest gain, kd = 0.0005 with e in mm, is 5e-10 with
/// e in nm). 0 switches a term off; a gain of 5e-324 or 1e-300 was taken, and its products
/// underflowed to 0 or a subnormal, so the term was off without a word.
pub const GAIN_MIN: f64 = 1e-12;

/// Largest |multiplier| of `fuzzy.correction_gains` and `feedforward.gain` (1: as
/// designed, 0: off): 1e6 times the design is far past any use, and overflow lay beyond.
pub const MULTIPLIER_MAX: f64 = 1e6;

/// Smallest non-zero |multiplier| of `fuzzy.correction_gains` and `feedforward.gain`: a
/// 1e-12 share of a correction or of ω_ff is none at all (a tuned ΔKd share is 9e-5, far
/// above). 0 switches it off; 5e-324 was taken and underflowed to nothing, silently.
pub const MULTIPLIER_MIN: f64 = 1e-12;

/// Largest |`pid.target_offset`| (m) a controller takes without knowing the robot. δ = l8·sin β
/// lies within ±l8 (the paper robot's l8 is 0.78 m at most), and a target is a few mm if
/// not 0: one of 1e300 was taken and ran the arm into its stop. [`build_for_robot`] also
/// refuses a target the robot's own l8 cannot reach.
pub const TARGET_OFFSET_MAX: f64 = 1.0;

/// Smallest non-zero |`pid.target_offset`| (m): a nanometre, far below any sensor of δ. A
/// target of 5e-324 m was taken: no file means it, and it is subnormal in the law.
pub const TARGET_OFFSET_MIN: f64 = 1e-9;

/// Shortest non-zero `pid.derivative_filter_time` and longest `pid.derivative_filter_time`
/// and `pid.tracking_time` (s): the sample periods' range ([`crate::SAMPLE_PERIOD_RANGE`]).
/// A filter far shorter than any sample is no filter (write 0), and a time constant longer
/// than 1000 s, longer than any run, does nothing within one: T_f = 1e300 s was taken and
/// silently froze the derivative term (its rate filter never moved), T_t = 1e300 s made
/// back-calculation bleed nothing.
pub const TIME_CONSTANT_RANGE: (f64, f64) = crate::SAMPLE_PERIOD_RANGE;

/// `(key, gain)`s 0 or within [`GAIN_MIN`] … [`GAIN_MAX`] in size, else the first that is
/// not, and why.
pub(crate) fn check_gains(gains: PidGains) -> Result<(), Refusal> {
    for (key, gain) in [
        ("pid.kp", gains.kp),
        ("pid.ki", gains.ki),
        ("pid.kd", gains.kd),
    ] {
        let size = gain.abs();
        if !(gain == 0.0 || (GAIN_MIN..=GAIN_MAX).contains(&size)) {
            return Err((
                key,
                "a gain must be a finite number within ±1e12 in the file's units (the paper's \
                 kp is 0.3 rad/s per mm): beyond that the law's products overflow; and 0 or at \
                 least 1e-12 in size (a smaller gain underflows, leaving its term silently \
                 off; write 0 to switch a term off)",
            ));
        }
    }
    Ok(())
}

/// `pid.target_offset` (m) 0 or within [`TARGET_OFFSET_MIN`] … [`TARGET_OFFSET_MAX`] in size
/// (for the laws that read it).
pub(crate) fn check_target_offset(x: f64) -> Result<(), Refusal> {
    if x == 0.0 || (TARGET_OFFSET_MIN..=TARGET_OFFSET_MAX).contains(&x.abs()) {
        return Ok(());
    }
    Err((
        "pid.target_offset",
        "must be a finite number of metres within ±1 (δ = l8·sin β is within ±l8; 0.01 is \
         10 mm), and 0 or at least 1e-9 (a nanometre) in size",
    ))
}

/// `x` is 0, or finite with its size within [`MULTIPLIER_MIN`] … [`MULTIPLIER_MAX`].
pub(crate) fn multiplier_ok(x: f64) -> bool {
    x == 0.0 || (MULTIPLIER_MIN..=MULTIPLIER_MAX).contains(&x.abs())
}

/// `pid.derivative_filter_time` (s) is 0 or within [`TIME_CONSTANT_RANGE`].
pub(crate) fn filter_time_ok(t: f64) -> bool {
    t == 0.0 || (TIME_CONSTANT_RANGE.0..=TIME_CONSTANT_RANGE.1).contains(&t)
}

/// `pid.tracking_time` (s) is positive and at most [`TIME_CONSTANT_RANGE`]'s longest (the
/// sample period is its floor, checked where it is known).
pub(crate) fn tracking_time_ok(t: f64) -> bool {
    t > 0.0 && t <= TIME_CONSTANT_RANGE.1
}

/// `x` is a scale within [`SCALE_RANGE`] (so finite and positive).
pub(crate) fn in_scale_range(x: f64) -> bool {
    (SCALE_RANGE.0..=SCALE_RANGE.1).contains(&x)
}

/// `b0` is finite and its size within [`INPUT_GAIN_RANGE`].
pub(crate) fn input_gain_ok(b0: f64) -> bool {
    (INPUT_GAIN_RANGE.0..=INPUT_GAIN_RANGE.1).contains(&b0.abs())
}

fn invalid(field: &'static str, reason: &'static str) -> ConfigError {
    ConfigError::Invalid { field, reason }
}

/// Builds the controller a config describes, for a loop of period `sample_period` (s). With
/// `fuzzy.table_grid`, the schedule of `parts` is tabulated here and the controller steps on
/// the table.
pub fn build(
    config: &ControllerConfig,
    limits: JointLimits,
    sample_period: f64,
    mut parts: BuildParts,
) -> Result<Box<dyn Controller + Send>, ConfigError> {
    if let (Some(grid), true) = (config.fuzzy.table_grid, config.kind.needs_schedule()) {
        let mut exact = parts
            .schedule
            .take()
            .ok_or(ConfigError::MissingSchedule(config.kind.name()))?;
        let (e, ec) = (config.fuzzy.error_range, config.fuzzy.error_rate_range);
        check_fuzzy_ranges(&config.fuzzy)?;
        let table = GainTable::tabulate(&mut *exact, (e[0], e[1]), (ec[0], ec[1]), grid, grid)
            .map_err(|_| invalid("fuzzy.table_grid", TABLE_GRID_RANGE))?;
        return assemble(
            config,
            limits,
            sample_period,
            Some(TableSchedule(Arc::new(table))),
            parts.balance,
            parts.input_gain,
        );
    }
    assemble(
        config,
        limits,
        sample_period,
        parts.schedule,
        parts.balance,
        parts.input_gain,
    )
}

/// Tables that many controllers of one description share (a sweep builds them once, not per
/// sample): the gain schedule on a grid ([`GainTable`]) and the zero-load inverse statics
/// ([`BalanceTable`]).
#[derive(Clone, Debug, Default)]
pub struct SharedTables {
    pub gains: Option<Arc<GainTable>>,
    pub balance: Option<Arc<BalanceTable>>,
}

impl SharedTables {
    /// The gain table of `config`'s schedule (the built-in rules named in `fuzzy.rules`
    /// unless `engine` is given) on `grid` × `grid` nodes over its `fuzzy.error_range` ×
    /// `fuzzy.error_rate_range`; `None` for kinds without a schedule.
    pub fn gain_table(
        config: &ControllerConfig,
        engine: Option<antisway_fuzzy::Engine>,
        grid: usize,
    ) -> Result<Option<(GainTable, crate::EngineSchedule)>, BuildError> {
        if !config.kind.needs_schedule() {
            return Ok(None);
        }
        check_fuzzy_ranges(&config.fuzzy)?;
        let mut exact = schedule_for(config, engine)?;
        let (e, ec) = (config.fuzzy.error_range, config.fuzzy.error_rate_range);
        let table = GainTable::tabulate(&mut exact, (e[0], e[1]), (ec[0], ec[1]), grid, grid)?;
        Ok(Some((table, exact)))
    }
}

/// As [`build`], with the schedule and the inverse statics from `tables`. The controller's
/// types are concrete (no dynamic dispatch inside its step), which is most of what makes a
/// tabulated step cheap.
pub fn build_tabulated(
    config: &ControllerConfig,
    limits: JointLimits,
    sample_period: f64,
    tables: &SharedTables,
    input_gain: Option<f64>,
) -> Result<Box<dyn Controller + Send>, ConfigError> {
    let balance = tables.balance.clone().map(TabulatedBalance);
    // A table over (at least) the fuzzy domains, as the sweeps' are, skips its saturation.
    let (e, ec) = (config.fuzzy.error_range, config.fuzzy.error_rate_range);
    match &tables.gains {
        Some(t) if t.covers((e[0], e[1]), (ec[0], ec[1])) => assemble(
            config,
            limits,
            sample_period,
            Some(CoveringTableSchedule(t.clone())),
            balance,
            input_gain,
        ),
        gains => assemble(
            config,
            limits,
            sample_period,
            gains.clone().map(TableSchedule),
            balance,
            input_gain,
        ),
    }
}

fn assemble<S, B>(
    config: &ControllerConfig,
    limits: JointLimits,
    sample_period: f64,
    schedule: Option<S>,
    balance: Option<B>,
    input_gain: Option<f64>,
) -> Result<Box<dyn Controller + Send>, ConfigError>
where
    S: GainSchedule + Send + 'static,
    B: BalancePose + Send + 'static,
{
    if !limits.is_valid() {
        return Err(ConfigError::Limits);
    }
    let (shortest, longest) = crate::SAMPLE_PERIOD_RANGE;
    if !(sample_period >= shortest && sample_period <= longest) {
        return Err(ConfigError::SamplePeriod);
    }
    let kind = config.kind;
    check_unused_sections(config)?;
    let pid = config.pid.settings();
    let gains = config.pid.gains();
    if kind != ControllerKind::None && kind != ControllerKind::Adrc {
        check_pid_section(&config.pid).map_err(|(key, r)| invalid(key, r))?;
        if pid.tracking_time < sample_period {
            return Err(invalid(
                "pid.tracking_time",
                "must be at least the sample period",
            ));
        }
    }
    let fuzzy = config.fuzzy.settings(gains, kind);
    if kind.needs_schedule() {
        fuzzy.check().map_err(|(key, r)| invalid(key, r))?;
    }
    Ok(match kind {
        ControllerKind::None => Box::new(Hold),
        ControllerKind::Pid => Box::new(Pid::new(gains, pid, limits)),
        ControllerKind::FuzzyPid => {
            let s = schedule.ok_or(ConfigError::MissingSchedule(kind.name()))?;
            Box::new(FuzzyPid::new(s, fuzzy, pid, limits))
        }
        ControllerKind::FeedforwardFuzzyPid => {
            let s = schedule.ok_or(ConfigError::MissingSchedule(kind.name()))?;
            let b = balance.ok_or(ConfigError::MissingBalance(kind.name()))?;
            let f = &config.feedforward;
            let b0 = f.input_gain.or(input_gain);
            if f.observer_bandwidth > 0.0 && b0.is_none() {
                return Err(invalid(
                    "feedforward.input_gain",
                    "the observer needs b0 = dδ/dθ1 (m/rad) or a robot model to compute it",
                ));
            }
            let ff = FeedforwardSettings {
                feedforward_gain: f.gain,
                observer_bandwidth: f.observer_bandwidth,
                input_gain: b0.unwrap_or(0.0),
            };
            ff.check(sample_period)
                .map_err(|(key, r)| invalid(key, r))?;
            Box::new(FeedforwardFuzzyPid::new(
                FuzzyPid::new(s, fuzzy, pid, limits),
                b,
                ff,
            ))
        }
        ControllerKind::Adrc => {
            let a = &config.adrc;
            let b0 = a
                .input_gain
                .or(input_gain)
                .ok_or(ConfigError::MissingInputGain)?;
            let s = AdrcSettings {
                target_offset: config.pid.target_offset,
                input_gain: b0,
                controller_bandwidth: a.controller_bandwidth,
                observer_bandwidth: a.observer_bandwidth,
            };
            s.check(sample_period).map_err(|(key, r)| invalid(key, r))?;
            Box::new(Adrc::new(s, limits))
        }
    })
}

/// `[pid]`'s own checks: (key, reason) of the first value that fails.
fn check_pid_section(pid: &PidConfig) -> Result<(), Refusal> {
    PidCore::check(&pid.settings())?;
    check_gains(pid.gains())
}

/// `fuzzy.error_range` and `fuzzy.error_rate_range` are finite with lo < hi (checked before
/// a schedule is tabulated over them).
fn check_fuzzy_ranges(f: &FuzzyConfig) -> Result<(), ConfigError> {
    for (key, r) in [
        ("fuzzy.error_range", f.error_range),
        ("fuzzy.error_rate_range", f.error_rate_range),
    ] {
        if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1]) {
            return Err(invalid(key, "must be [lo, hi] with lo < hi, both finite"));
        }
    }
    Ok(())
}

/// The first key of `$section` whose value in `$a` differs from `$d`'s (NaN differs from
/// everything).
macro_rules! first_changed {
    ($a:expr, $d:expr, $section:literal, [$($field:ident),* $(,)?]) => {{
        let mut key: Option<&'static str> = None;
        $(
            if key.is_none() && $a.$field != $d.$field {
                key = Some(concat!($section, ".", stringify!($field)));
            }
        )*
        key
    }};
}

/// Who reads a section, for [`ConfigError::UnusedSection`] (a test checks it against
/// [`ControllerKind::sections`]).
fn readers(section: &str) -> &'static str {
    match section {
        "pid" => {
            "`pid`, `fuzzy-pid` and `feedforward-fuzzy-pid` (`adrc` reads only `pid.target_offset`)"
        }
        "fuzzy" => "`fuzzy-pid` and `feedforward-fuzzy-pid`",
        "feedforward" => "`feedforward-fuzzy-pid`",
        _ => "`adrc`",
    }
}

/// A section `config.kind` does not read must be at its defaults (as written configs, such as
/// `optimize`'s, carry every section; an absent section is at its defaults too): a value
/// changed there would change nothing, so it is refused, naming the first such key, the
/// section and the kinds that read it. `adrc` reads `pid.target_offset` and nothing else of
/// `[pid]`.
fn check_unused_sections(config: &ControllerConfig) -> Result<(), ConfigError> {
    let kind = config.kind;
    let unused = |section: &str| !kind.sections().contains(&section);
    let refuse = |section: &'static str, key: &'static str| ConfigError::UnusedSection {
        kind: kind.name(),
        section,
        key,
        readers: readers(section),
    };
    if unused("pid") {
        let (mut p, d) = (config.pid.clone(), PidConfig::default());
        if kind == ControllerKind::Adrc {
            p.target_offset = d.target_offset;
        }
        let key = first_changed!(
            p,
            d,
            "pid",
            [
                target_offset,
                kp,
                ki,
                kd,
                offset_scale,
                speed_scale,
                direction,
                derivative_filter_time,
                anti_windup,
                tracking_time,
                bumpless_start,
                rate_source,
            ]
        )
        .or((p != d).then_some("pid"));
        if let Some(key) = key {
            return Err(refuse("pid", key));
        }
    }
    if unused("fuzzy") {
        let (f, d) = (&config.fuzzy, FuzzyConfig::default());
        let key = first_changed!(
            f,
            d,
            "fuzzy",
            [
                rules,
                file,
                error_gain,
                error_rate_gain,
                error_range,
                error_rate_range,
                correction_gains,
                nonnegative_gains,
                table_grid,
            ]
        )
        .or((*f != d).then_some("fuzzy"));
        if let Some(key) = key {
            return Err(refuse("fuzzy", key));
        }
    }
    if unused("feedforward") {
        let (f, d) = (&config.feedforward, FeedforwardConfig::default());
        let key = first_changed!(
            f,
            d,
            "feedforward",
            [gain, observer_bandwidth, input_gain, table_points]
        )
        .or((*f != d).then_some("feedforward"));
        if let Some(key) = key {
            return Err(refuse("feedforward", key));
        }
    }
    if unused("adrc") {
        let (a, d) = (&config.adrc, AdrcConfig::default());
        let key = first_changed!(
            a,
            d,
            "adrc",
            [input_gain, controller_bandwidth, observer_bandwidth]
        )
        .or((*a != d).then_some("adrc"));
        if let Some(key) = key {
            return Err(refuse("adrc", key));
        }
    }
    Ok(())
}

/// b0 = ∂δ/∂θ1 (m/rad) with the forearm held on the line (the wheel sticking: the
/// forearm's absolute angle ψ = φ − θ1 fixed, so φ moves with θ1): how far one radian
/// of forearm pitch moves the box before the swing responds — the kinematic input gain
/// the ADRC law inverts (≈ −l1 at the symmetric pose). Evaluated at the zero-wind,
/// zero-friction rest pose of θ1 = θ5 = 0.
pub fn kinematic_input_gain(robot: &antisway_model::Robot) -> Option<f64> {
    let rest = robot
        .static_equilibrium(0.0, 0.0, antisway_model::Loads::NONE)
        .ok()?;
    let h = 1e-6;
    let at = |th1: f64| {
        robot.body_offset(&antisway_model::Pose {
            forearm_pitch: th1,
            rear_pitch: 0.0,
            body_tilt: rest.pose.body_tilt + th1,
        })
    };
    let b0 = (at(h) - at(-h)) / (2.0 * h);
    b0.is_finite().then_some(b0)
}

/// Builds any controller for a robot: the schedule from the built-in rules named in
/// `fuzzy.rules` unless `engine` is given (the caller reads `fuzzy.file`), the inverse
/// statics and b0 from `robot`. `wind_lever` is where the robot model's wind acts
/// below the box centre (m).
pub fn build_for_robot(
    config: &ControllerConfig,
    limits: JointLimits,
    sample_period: f64,
    robot: &antisway_model::Robot,
    wind_lever: f64,
    engine: Option<antisway_fuzzy::Engine>,
) -> Result<Box<dyn Controller + Send>, BuildError> {
    // δ = l8·sin β, and l8 = |B → O| is at most l1 + l6 (Robot::box_distance at θ1 = 0).
    let reach = robot.box_arm_length + robot.forearm_length;
    if config.kind != ControllerKind::None && config.pid.target_offset.abs() >= reach {
        return Err(BuildError::Config(invalid(
            "pid.target_offset",
            "must lie within ±l8, the box's distance from the line (at most box_arm_length + \
             forearm_length; 0.78 m on the paper's robot): δ = l8·sin β cannot reach it",
        )));
    }
    let mut parts = BuildParts::default();
    if config.kind.needs_schedule() {
        if engine.is_none() && config.fuzzy.file.is_some() {
            return Err(BuildError::Config(ConfigError::MissingSchedule(
                config.kind.name(),
            )));
        }
        let schedule = schedule_for(config, engine)?;
        parts.schedule = Some(Box::new(schedule));
    }
    if config.kind == ControllerKind::FeedforwardFuzzyPid {
        parts.balance = Some(match config.feedforward.table_points {
            None => Box::new(crate::ModelBalance::new(robot.clone(), wind_lever)),
            Some(points) => {
                let table = BalanceTable::for_robot(robot, wind_lever, points)
                    .ok_or(invalid("feedforward.table_points", TABLE_POINTS_RANGE))?;
                Box::new(TabulatedBalance(Arc::new(table)))
            }
        });
    }
    parts.input_gain = kinematic_input_gain(robot);
    Ok(build(config, limits, sample_period, parts)?)
}

/// The exact gain schedule of `config`: `engine` (the caller read `fuzzy.file`) or the built-in
/// rules named in `fuzzy.rules`, its inputs and outputs matched by name and its input ranges
/// checked against `fuzzy.error_range` / `fuzzy.error_rate_range`
/// ([`crate::EngineSchedule::check_domains`]).
pub fn schedule_for(
    config: &ControllerConfig,
    engine: Option<antisway_fuzzy::Engine>,
) -> Result<crate::EngineSchedule, crate::ScheduleError> {
    let schedule = match engine {
        Some(e) => crate::EngineSchedule::new(e)?,
        None => crate::EngineSchedule::builtin(&config.fuzzy.rules)?,
    };
    let (e, ec) = (config.fuzzy.error_range, config.fuzzy.error_rate_range);
    // A malformed domain is reported by the settings check, with its own message.
    let valid = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] < r[1];
    if valid(e) && valid(ec) {
        schedule.check_domains((e[0], e[1]), (ec[0], ec[1]))?;
    }
    Ok(schedule)
}

/// Why [`build_for_robot`] failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("fuzzy schedule: {0}")]
    Schedule(#[from] crate::ScheduleError),
    #[error("fuzzy schedule table: {0}")]
    Table(#[from] crate::GainTableError),
}

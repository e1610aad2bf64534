//! The sweep specification (`SPEC.toml`): base scenario, controllers, sample count, seed,
//! distributions over scenario parameters, safety limits and (optionally) what to optimise.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::SpecError;

/// A whole sweep specification, as read from `SPEC.toml`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// The base scenario: a built-in name (e.g. `paper-calm`) or a path to a scenario TOML,
    /// relative to [`SweepSpec::base_dir`]. Every sampled parameter overrides a field of it.
    pub scenario: String,
    /// Controllers to compare: built-in kinds (`none`, `pid`, `fuzzy-pid`, …) or paths to
    /// controller files. Every controller sees the same samples (common random numbers).
    #[serde(deserialize_with = "names")]
    pub controllers: Vec<String>,
    /// Number of sampled scenarios N (each is run once per controller).
    #[serde(deserialize_with = "whole")]
    pub samples: u64,
    /// Seed of the whole sweep: sample i's draws depend only on (seed, i).
    #[serde(deserialize_with = "whole")]
    pub seed: u64,
    /// Limits whose crossing counts a run as unsafe.
    #[serde(default)]
    pub safety: Safety,
    /// Distributions over scenario parameters, by parameter name.
    #[serde(default, deserialize_with = "parameter_table")]
    pub parameters: BTreeMap<String, Distribution>,
    /// Evaluate fuzzy gain schedules from a tabulated `n` × `n` surface (bilinear
    /// interpolation) instead of the exact engine: much faster, at an error that the sweep
    /// measures and prints. Absent: the exact engine, as `antisway reproduce` uses.
    #[serde(default, deserialize_with = "some_whole")]
    pub fuzzy_surface_grid: Option<usize>,
    /// Settings of `antisway optimize` (not run by `antisway sweep`, which says so).
    #[serde(default)]
    pub optimize: Option<OptimizeSpec>,
    /// Where the spec's relative file names (scenario, controllers) start, itself relative
    /// to the spec file's directory. Absent: that directory. A spec written with
    /// command-line overrides (`DIR/spec.toml`) names its original directory here, so that
    /// it runs from wherever it is.
    #[serde(default)]
    pub base_dir: Option<String>,
}

/// Safety limits. A run "crosses a limit" when any given limit is exceeded.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(
    deny_unknown_fields,
    expecting = "a [safety] table, e.g. max_peak_offset_mm = 5.0"
)]
pub struct Safety {
    /// Largest allowed peak |δ| (mm, as shown to people).
    #[serde(default = "default_max_peak_offset_mm")]
    pub max_peak_offset_mm: f64,
    /// Largest allowed |β| (degrees), if any.
    #[serde(default)]
    pub max_swing_angle_deg: Option<f64>,
}

fn default_max_peak_offset_mm() -> f64 {
    10.0
}

impl Default for Safety {
    fn default() -> Self {
        Safety {
            max_peak_offset_mm: default_max_peak_offset_mm(),
            max_swing_angle_deg: None,
        }
    }
}

/// A value of a sampled parameter: a number (SI units) or a word (e.g. a wind side).
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum Value {
    Number(f64),
    Text(String),
}

/// By hand, not `untagged`: serde's untagged enums answer anything else (a `true`, an array)
/// with "data did not match any variant of untagged enum Value", which names neither what was
/// found nor what is wanted.
impl<'de> Deserialize<'de> for Value {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = Value;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number (SI units) or a quoted word such as \"tail\"")
            }
            fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
                Ok(Value::Number(v))
            }
            fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
                Ok(Value::Number(v as f64))
            }
            fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
                Ok(Value::Number(v as f64))
            }
            fn visit_str<E>(self, v: &str) -> Result<Value, E> {
                Ok(Value::Text(v.to_string()))
            }
        }
        d.deserialize_any(Visit)
    }
}

/// A distribution over one scenario parameter.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(
    tag = "dist",
    rename_all = "kebab-case",
    deny_unknown_fields,
    expecting = "a distribution table, e.g. { dist = \"uniform\", low = 0.0, high = 1.0 }"
)]
pub enum Distribution {
    /// Always the same value.
    Constant { value: Value },
    /// Uniform on [low, high).
    Uniform { low: f64, high: f64 },
    /// Normal with the given mean and standard deviation, optionally truncated to
    /// [min, max] by redrawing (never by clamping).
    Normal {
        mean: f64,
        std: f64,
        #[serde(default)]
        min: Option<f64>,
        #[serde(default)]
        max: Option<f64>,
    },
    /// Log-normal: ln X is normal with mean `mu` and standard deviation `sigma`
    /// (so the median is e^mu).
    LogNormal { mu: f64, sigma: f64 },
    /// One of the listed values, equally likely unless `weights` are given.
    Choice {
        #[serde(deserialize_with = "choice_values")]
        values: Vec<Value>,
        #[serde(default, deserialize_with = "some_weights")]
        weights: Option<Vec<f64>>,
    },
}

/// The statistic of peak |δ| that `antisway optimize` minimises.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Statistic {
    P50,
    P90,
    #[default]
    P95,
    P99,
    Max,
    Mean,
}

/// By hand: serde's "unknown variant `p100`" is jargon, and a number was answered with an
/// example about wind sides.
impl<'de> Deserialize<'de> for Statistic {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl serde::de::Visitor<'_> for Visit {
            type Value = Statistic;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "one of the words \"p50\", \"p90\", \"p95\", \"p99\", \"max\", \"mean\"",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Statistic, E> {
                Statistic::ALL
                    .into_iter()
                    .find(|s| s.name() == v)
                    .ok_or_else(|| {
                        E::custom(format!(
                            "unknown statistic \"{v}\"; use one of p50, p90, p95, p99, max, mean (of peak |δ| over the training set)"
                        ))
                    })
            }
        }
        d.deserialize_any(Visit)
    }
}

impl Statistic {
    /// Every statistic, in the order of the docs.
    pub const ALL: [Statistic; 6] = [
        Statistic::P50,
        Statistic::P90,
        Statistic::P95,
        Statistic::P99,
        Statistic::Max,
        Statistic::Mean,
    ];

    /// The quantile (0..=1) this statistic stands for, or None for the mean.
    pub fn quantile(self) -> Option<f64> {
        match self {
            Statistic::P50 => Some(0.50),
            Statistic::P90 => Some(0.90),
            Statistic::P95 => Some(0.95),
            Statistic::P99 => Some(0.99),
            Statistic::Max => Some(1.0),
            Statistic::Mean => None,
        }
    }

    /// Its name as written in specs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Statistic::P50 => "p50",
            Statistic::P90 => "p90",
            Statistic::P95 => "p95",
            Statistic::P99 => "p99",
            Statistic::Max => "max",
            Statistic::Mean => "mean",
        }
    }
}

/// Settings of `antisway optimize`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(
    deny_unknown_fields,
    expecting = "an [optimize] table, e.g. controller = \"paper_pid.toml\" and train_samples = 30"
)]
pub struct OptimizeSpec {
    /// The controller to tune: a built-in kind or a controller file.
    pub controller: String,
    /// Names of the controller parameters to tune (all tunable ones if empty).
    #[serde(default, deserialize_with = "paths")]
    pub tune: Vec<String>,
    /// The statistic of peak |δ| over the training set to minimise.
    #[serde(default)]
    pub statistic: Statistic,
    /// Number of training scenarios (sample indices 0..train_samples of the sweep's seed).
    #[serde(deserialize_with = "whole")]
    pub train_samples: u64,
    /// Number of held-out scenarios, drawn from a seed stream of their own
    /// (`seed::held_out_seed(seed)`), so they never coincide with the training ones.
    #[serde(deserialize_with = "whole")]
    pub test_samples: u64,
    /// Largest number of Nelder–Mead iterations.
    #[serde(default = "default_max_iterations", deserialize_with = "whole")]
    pub max_iterations: u64,
    /// Initial simplex step in log space: each tuned parameter starts at value·e^±step.
    #[serde(default = "default_initial_step")]
    pub initial_step: f64,
    /// The least delay margin (ms) a candidate's loops may have on the base scenario, both
    /// with the wheel slipping and held (linear analysis, `antisway analyze`); candidates below
    /// it, or with an unstable loop, are not run. None: no bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_delay_margin_ms: Option<f64>,
}

/// A whole number ≥ 0: serde's own answer to `-1` is "invalid value: integer `-1`, expected
/// u64".
struct Whole;

impl serde::de::Visitor<'_> for Whole {
    type Value = u64;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a whole number ≥ 0")
    }
    fn visit_u64<E>(self, v: u64) -> Result<u64, E> {
        Ok(v)
    }
    fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<u64, E> {
        u64::try_from(v).map_err(|_| E::custom(format!("expected a whole number ≥ 0, got {v}")))
    }
}

fn whole<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    d.deserialize_any(Whole)
}

fn some_whole<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    let n = d.deserialize_any(Whole)?;
    usize::try_from(n)
        .map(Some)
        .map_err(|_| serde::de::Error::custom(format!("{n} is too large")))
}

/// An array of `T`, saying `what` it is when given something else (serde says "expected a
/// sequence").
struct ArrayOf<T>(&'static str, std::marker::PhantomData<T>);

impl<'de, T: Deserialize<'de>> serde::de::Visitor<'de> for ArrayOf<T> {
    type Value = Vec<T>;
    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str(self.0)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec<T>, A::Error> {
        let mut out = Vec::new();
        while let Some(x) = seq.next_element()? {
            out.push(x);
        }
        Ok(out)
    }
}

fn names<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    d.deserialize_any(ArrayOf(
        "an array of names in quotes, e.g. [\"none\", \"paper_pid.toml\"]",
        std::marker::PhantomData,
    ))
}

fn paths<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    d.deserialize_any(ArrayOf(
        "an array of controller parameters in quotes, e.g. [\"pid.kp\", \"pid.kd\"]",
        std::marker::PhantomData,
    ))
}

fn choice_values<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Value>, D::Error> {
    d.deserialize_any(ArrayOf(
        "an array of values, e.g. [\"tail\", \"head\"] or [0.5, 1.0]",
        std::marker::PhantomData,
    ))
}

fn some_weights<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
    d.deserialize_any(ArrayOf(
        "an array of numbers, one per value, e.g. [0.2, 0.8]",
        std::marker::PhantomData,
    ))
    .map(Some)
}

fn parameter_table<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> Result<BTreeMap<String, Distribution>, D::Error> {
    struct Visit;
    impl<'de> serde::de::Visitor<'de> for Visit {
        type Value = BTreeMap<String, Distribution>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a [parameters] table, e.g. wind_speed = { dist = \"uniform\", low = 0.0, high = 12.0 }")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut map: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = BTreeMap::new();
            while let Some((k, Checked(v))) = map.next_entry()? {
                out.insert(k, v);
            }
            Ok(out)
        }
    }
    d.deserialize_any(Visit)
}

/// A distribution, read with its form checked first: serde's tagged enum answered an array
/// with "missing field `dist`" and `dist = 1` with "expected variant identifier".
struct Checked(Distribution);

impl<'de> Deserialize<'de> for Checked {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let kinds = "\"constant\", \"uniform\", \"normal\", \"log-normal\" or \"choice\"";
        let v = toml::Value::deserialize(d)?;
        let toml::Value::Table(t) = &v else {
            return Err(D::Error::custom(format!(
                "expected a distribution table, e.g. {{ dist = \"uniform\", low = 0.0, high = 1.0 }}, got {}",
                describe(&v)
            )));
        };
        match t.get("dist") {
            None => {
                return Err(D::Error::custom(format!(
                    "the distribution has no `dist`; set it to {kinds}"
                )))
            }
            Some(toml::Value::String(_)) => {}
            Some(other) => {
                return Err(D::Error::custom(format!(
                    "`dist` must be one of the words {kinds}, got {}",
                    describe(other)
                )))
            }
        }
        Distribution::deserialize(v)
            .map(Checked)
            .map_err(|e| D::Error::custom(e.message()))
    }
}

/// What a TOML value is, for a message.
fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("the string \"{s}\""),
        toml::Value::Integer(i) => format!("the number {i}"),
        toml::Value::Float(x) => format!("the number {}", r(*x)),
        toml::Value::Boolean(b) => format!("`{b}`"),
        toml::Value::Datetime(d) => format!("the date {d}"),
        toml::Value::Array(_) => "an array".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}

fn default_max_iterations() -> u64 {
    120
}

fn default_initial_step() -> f64 {
    0.5
}

impl SweepSpec {
    /// Parses and checks a spec. `known` lists the parameter names the evaluator understands.
    pub fn from_toml(text: &str, known: &[String]) -> Result<SweepSpec, SpecError> {
        let spec = SweepSpec::parse_unchecked(text)?;
        spec.validate(known)?;
        Ok(spec)
    }

    /// Parses a spec without [`SweepSpec::validate`] (whose parameter names need the base
    /// scenario the spec names), with the hints of [`SweepSpec::from_toml`] on its form.
    pub fn parse_unchecked(text: &str) -> Result<SweepSpec, SpecError> {
        let raw: toml::Table = toml::from_str(text)
            .map_err(|e| SpecError::Parse(antisway_model::plain_toml_message(&e.to_string())))?;
        // `wind.edge = { … }` unquoted is a TOML sub-table, not a parameter named "wind.edge".
        if let Some(toml::Value::Table(params)) = raw.get("parameters") {
            for (name, v) in params {
                if !v.is_table() {
                    return Err(SpecError::invalid(
                        &format!("parameters.{name}"),
                        "expected a distribution table, e.g. { dist = \"uniform\", low = 0.0, high = 1.0 }",
                    ));
                }
                if let toml::Value::Table(t) = v {
                    if !t.contains_key("dist") {
                        if let Some((sub, toml::Value::Table(_))) = t.iter().next() {
                            return Err(SpecError::invalid(
                                &format!("parameters.{name}"),
                                &format!("has no `dist`; to sample the scenario field {name}.{sub}, quote its path: \"{name}.{sub}\" = {{ dist = … }}"),
                            ));
                        }
                    }
                }
            }
        }
        toml::from_str(text)
            .map_err(|e| SpecError::Parse(antisway_model::plain_toml_message(&e.to_string())))
    }

    /// Checks everything that serde cannot: counts, ranges and parameter names.
    pub fn validate(&self, known: &[String]) -> Result<(), SpecError> {
        if self.samples == 0 {
            return Err(SpecError::invalid("samples", "must be at least 1"));
        }
        if self.samples > MAX_SAMPLES {
            return Err(SpecError::invalid("samples", &too_many(self.samples)));
        }
        if self.controllers.is_empty() {
            return Err(SpecError::invalid(
                "controllers",
                "name at least one controller",
            ));
        }
        let mut seen = std::collections::BTreeSet::new();
        for c in &self.controllers {
            if !seen.insert(c) {
                return Err(SpecError::invalid(
                    "controllers",
                    &format!("`{c}` is listed twice; list each controller once"),
                ));
            }
        }
        if let Some(n) = self.fuzzy_surface_grid {
            if !(2..=4001).contains(&n) {
                return Err(SpecError::invalid(
                    "fuzzy_surface_grid",
                    "must be between 2 and 4001 points per axis",
                ));
            }
        }
        let s = &self.safety;
        let m = s.max_peak_offset_mm;
        if !(MIN_LIMIT_MM..=MAX_LIMIT_MM).contains(&m) {
            return Err(SpecError::invalid(
                "safety.max_peak_offset_mm",
                &format!(
                    "must be a positive number of mm from {} to {} (1 km), got {}",
                    r(MIN_LIMIT_MM),
                    r(MAX_LIMIT_MM),
                    r(m)
                ),
            ));
        }
        if let Some(a) = s.max_swing_angle_deg {
            if !(MIN_LIMIT_DEG..=180.0).contains(&a) {
                return Err(SpecError::invalid(
                    "safety.max_swing_angle_deg",
                    &format!(
                        "must be a positive number of degrees from {} to 180 (|β| cannot exceed 180°), got {}",
                        r(MIN_LIMIT_DEG),
                        r(a)
                    ),
                ));
            }
        }
        for (name, dist) in &self.parameters {
            if !known.contains(name) {
                return Err(SpecError::UnknownParameter {
                    name: name.clone(),
                    known: known.join(", "),
                });
            }
            dist.validate(&format!("parameters.{name}"))?;
        }
        if let Some(o) = &self.optimize {
            o.validate()?;
        }
        Ok(())
    }
}

impl OptimizeSpec {
    /// Checks the `[optimize]` settings (those [`SweepSpec::validate`] checks in a spec, and
    /// `optimize::optimize` in settings given to it directly): the first bad one's key and why.
    pub fn validate(&self) -> Result<(), SpecError> {
        let o = self;
        if o.train_samples == 0 {
            return Err(SpecError::invalid(
                "optimize.train_samples",
                "must be at least 1",
            ));
        }
        if o.test_samples == 0 {
            return Err(SpecError::invalid(
                "optimize.test_samples",
                "must be at least 1",
            ));
        }
        for (field, n) in [
            ("optimize.train_samples", o.train_samples),
            ("optimize.test_samples", o.test_samples),
        ] {
            if n > MAX_SAMPLES {
                return Err(SpecError::invalid(field, &too_many(n)));
            }
        }
        if o.train_samples > MAX_TRAIN_SAMPLES {
            return Err(SpecError::invalid(
                "optimize.train_samples",
                &format!(
                    "{} is more than the tuning holds (at most {MAX_TRAIN_SAMPLES}): every evaluation reruns the whole training set, so it is prepared once and kept, about 1.6 MB per 41 s crossing ({MAX_TRAIN_SAMPLES} take 6.5 GB); tune on fewer and judge on optimize.test_samples, which runs in batches",
                    o.train_samples
                ),
            ));
        }
        if o.max_iterations == 0 {
            return Err(SpecError::invalid(
                "optimize.max_iterations",
                "must be at least 1",
            ));
        }
        if o.max_iterations > MAX_ITERATIONS {
            return Err(SpecError::invalid(
                "optimize.max_iterations",
                &format!(
                    "{} is more than a tuning runs (at most {MAX_ITERATIONS}; each iteration runs the training set once or more, and Nelder–Mead stops at its tolerance long before)",
                    o.max_iterations
                ),
            ));
        }
        if !(MIN_INITIAL_STEP..=MAX_INITIAL_STEP).contains(&o.initial_step) {
            return Err(SpecError::invalid(
                "optimize.initial_step",
                &format!(
                    "must be a positive number from {} to {} (each tuned parameter starts at value·e^±step; e^{} ≈ 22 000×), got {}",
                    r(MIN_INITIAL_STEP),
                    r(MAX_INITIAL_STEP),
                    r(MAX_INITIAL_STEP),
                    r(o.initial_step)
                ),
            ));
        }
        if let Some(m) = o.min_delay_margin_ms {
            if !(MIN_DELAY_MARGIN_MS..=MAX_DELAY_MARGIN_MS).contains(&m) {
                return Err(SpecError::invalid(
                    "optimize.min_delay_margin_ms",
                    &format!(
                        "must be a positive number of milliseconds from {} to {} (1000 s), got {}",
                        r(MIN_DELAY_MARGIN_MS),
                        r(MAX_DELAY_MARGIN_MS),
                        r(m)
                    ),
                ));
            }
        }
        Ok(())
    }
}

impl Distribution {
    fn validate(&self, field: &str) -> Result<(), SpecError> {
        let finite = |v: f64, what: &str| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(SpecError::invalid(
                    &format!("{field}.{what}"),
                    "must be a finite number",
                ))
            }
        };
        match self {
            Distribution::Constant { value } => {
                if let Value::Number(v) = value {
                    finite(*v, "value")?;
                }
            }
            Distribution::Uniform { low, high } => {
                finite(*low, "low")?;
                finite(*high, "high")?;
                if low >= high {
                    return Err(SpecError::invalid(
                        field,
                        &format!("uniform needs low < high (got low = {}, high = {}); use dist = \"constant\" for a fixed value", r(*low), r(*high)),
                    ));
                }
                if !(high - low).is_finite() {
                    return Err(SpecError::invalid(
                        field,
                        &format!("high − low overflows f64 (low = {}, high = {}); choose a range of at most 1.7e308", r(*low), r(*high)),
                    ));
                }
                if high - low < MIN_UNIFORM_WIDTH {
                    return Err(SpecError::invalid(
                        field,
                        &format!("high − low = {} is no range (less than {}: every draw is `low` to within it; low = {}, high = {}); use dist = \"constant\" for a fixed value, or widen it", r(high - low), r(MIN_UNIFORM_WIDTH), r(*low), r(*high)),
                    ));
                }
            }
            Distribution::Normal {
                mean,
                std,
                min,
                max,
            } => {
                finite(*mean, "mean")?;
                finite(*std, "std")?;
                if *std < 0.0 {
                    return Err(SpecError::invalid(
                        &format!("{field}.std"),
                        &format!("a standard deviation cannot be negative (got {})", r(*std)),
                    ));
                }
                if let (Some(lo), Some(hi)) = (min, max) {
                    if lo >= hi {
                        return Err(SpecError::invalid(
                            field,
                            &format!("needs min < max (got {} and {})", r(*lo), r(*hi)),
                        ));
                    }
                }
                if let Some(lo) = min {
                    finite(*lo, "min")?;
                }
                if let Some(hi) = max {
                    finite(*hi, "max")?;
                }
                // An unbounded side must not draw ±∞ (mean + z·std overflows for large std).
                for (bound, sign, name) in [(min, -1.0, "min"), (max, 1.0, "max")] {
                    if bound.is_none() && !(mean + sign * DRAW_SIGMAS * std).is_finite() {
                        return Err(SpecError::invalid(
                            field,
                            &format!(
                                "a normal of std {} with no `{name}` can draw values beyond f64 (±∞); bound it with `min` and `max`",
                                r(*std)
                            ),
                        ));
                    }
                }
                // Truncation by redrawing must be able to succeed: the mean (std = 0) or
                // enough probability mass has to lie inside.
                let lo = min.unwrap_or(f64::NEG_INFINITY);
                let hi = max.unwrap_or(f64::INFINITY);
                if *std == 0.0 && !(lo..=hi).contains(mean) {
                    return Err(SpecError::invalid(
                        field,
                        "std = 0 and the mean lies outside [min, max]",
                    ));
                }
                if *std > 0.0 && ((lo - mean) / std > 3.0 || (mean - hi) / std > 3.0) {
                    return Err(SpecError::invalid(
                        field,
                        "[min, max] lies more than 3 standard deviations from the mean; redrawing would rarely hit it — choose a uniform distribution",
                    ));
                }
                // A window narrow against std holds little mass even about the mean.
                let inside = normal_mass(lo, hi, *mean, *std);
                if *std > 0.0 && inside < MIN_TRUNCATED_MASS {
                    return Err(SpecError::invalid(
                        field,
                        &format!(
                            "[min, max] holds only {inside:.1e} of the normal's probability (at least {MIN_TRUNCATED_MASS} is needed to redraw into it); widen it, or use a uniform or a constant"
                        ),
                    ));
                }
            }
            Distribution::LogNormal { mu, sigma } => {
                finite(*mu, "mu")?;
                finite(*sigma, "sigma")?;
                if *sigma >= 0.0 && !(mu + DRAW_SIGMAS * sigma).exp().is_finite() {
                    return Err(SpecError::invalid(
                        field,
                        &format!(
                            "a log-normal of mu {} and sigma {} draws values beyond f64 (e^(mu + {DRAW_SIGMAS} sigma) overflows to ∞); choose mu + {DRAW_SIGMAS}·sigma below 709",
                            r(*mu),
                            r(*sigma)
                        ),
                    ));
                }
                // Nor below: e^(mu − 10 sigma) underflowing to 0 (mu = −1e300 drew only 0).
                if *sigma >= 0.0 && (mu - DRAW_SIGMAS * sigma).exp() == 0.0 {
                    return Err(SpecError::invalid(
                        field,
                        &format!(
                            "a log-normal of mu {} and sigma {} draws values that are 0 in f64 (e^(mu − {DRAW_SIGMAS} sigma) underflows to 0); choose mu − {DRAW_SIGMAS}·sigma above −745",
                            r(*mu),
                            r(*sigma)
                        ),
                    ));
                }
                if *sigma < 0.0 {
                    return Err(SpecError::invalid(
                        &format!("{field}.sigma"),
                        &format!(
                            "a standard deviation cannot be negative (got {})",
                            r(*sigma)
                        ),
                    ));
                }
            }
            Distribution::Choice { values, weights } => {
                if values.is_empty() {
                    return Err(SpecError::invalid(
                        &format!("{field}.values"),
                        "list at least one value",
                    ));
                }
                for (i, v) in values.iter().enumerate() {
                    if let Value::Number(x) = v {
                        finite(*x, "values")?;
                    }
                    if values[..i].contains(v) {
                        return Err(SpecError::invalid(
                            &format!("{field}.values"),
                            &format!(
                                "{} is listed twice; list each value once (give `weights` to make one likelier)",
                                crate::record::readable_value(v)
                            ),
                        ));
                    }
                }
                if let Some(w) = weights {
                    if w.len() != values.len() {
                        return Err(SpecError::invalid(
                            &format!("{field}.weights"),
                            &format!("has {} entries but values has {}", w.len(), values.len()),
                        ));
                    }
                    if w.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                        return Err(SpecError::invalid(
                            &format!("{field}.weights"),
                            "weights must be finite and ≥ 0",
                        ));
                    }
                    if w.iter().sum::<f64>() <= 0.0 {
                        return Err(SpecError::invalid(
                            &format!("{field}.weights"),
                            "at least one weight must be > 0",
                        ));
                    }
                    if !w.iter().sum::<f64>().is_finite() {
                        return Err(SpecError::invalid(
                            &format!("{field}.weights"),
                            "their sum overflows f64; weights are relative, so scale them down (e.g. to sum to 1)",
                        ));
                    }
                    // A weight lost against the largest (1e300 beside 0.4: the running sum
                    // the draw uses does not change by it) would be drawn never, not rarely.
                    let largest = w.iter().copied().fold(0.0, f64::max);
                    if let Some((i, x)) = w
                        .iter()
                        .enumerate()
                        .find(|(_, x)| **x > 0.0 && **x * MAX_WEIGHT_RATIO < largest)
                    {
                        return Err(SpecError::invalid(
                            &format!("{field}.weights"),
                            &format!(
                                "weights[{i}] = {} is more than {} times smaller than the largest, {}: it would never be drawn; weights are relative, so write 0 for a value never drawn, or bring them within a factor of {} of each other",
                                r(*x),
                                r(MAX_WEIGHT_RATIO),
                                r(largest),
                                r(MAX_WEIGHT_RATIO)
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// Most samples one sweep may have: its records (about 200 bytes per run and controller)
/// are held in memory until written, and every shard draws and checks all samples at its
/// start. 10⁸ samples of 4 controllers would be 80 GB of records and, at a few hundred
/// runs per second per machine, weeks of a large cluster.
pub const MAX_SAMPLES: u64 = 100_000_000;

fn too_many(n: u64) -> String {
    format!(
        "{n} is more than one sweep holds (at most {MAX_SAMPLES}); run several sweeps with different seeds and compare or combine their samples.csv"
    )
}

/// Safety limits: a peak |δ| limit from 1 nm to 1 km (a limit beyond them is a typo, a
/// unit slip or a wish for no limit, and printed 309 digits in the table).
pub const MIN_LIMIT_MM: f64 = 1e-6;
pub const MAX_LIMIT_MM: f64 = 1e6;
/// Least swing-angle limit (degrees); the largest is 180°.
pub const MIN_LIMIT_DEG: f64 = 1e-6;
/// `optimize.initial_step`, in log space: below 1e-6 the simplex does not move a parameter
/// by more than rounding; above 10 its vertices are 22 000× the start (and from 710, ∞).
pub const MIN_INITIAL_STEP: f64 = 1e-6;
pub const MAX_INITIAL_STEP: f64 = 10.0;
/// `optimize.min_delay_margin_ms`: from 1 ns to 1000 s.
pub const MIN_DELAY_MARGIN_MS: f64 = 1e-6;
pub const MAX_DELAY_MARGIN_MS: f64 = 1e6;

/// Most training scenarios of `antisway optimize` (`optimize.train_samples`): unlike a sweep's
/// samples, which are prepared in batches, the training set is prepared once and held for
/// every evaluation, at about 1.6 MB per prepared 41 s crossing (see `run::PREPARE_BATCH`), so
/// the bound keeps it to a few GB; `MAX_SAMPLES` would have been terabytes.
pub const MAX_TRAIN_SAMPLES: u64 = 4096;

/// Most Nelder–Mead iterations of `antisway optimize` (`optimize.max_iterations`): each runs
/// the training set once or more, and the simplex meets its tolerance within hundreds (the
/// shipped specs allow 25); 4.6e18 was taken, a run without end.
pub const MAX_ITERATIONS: u64 = 100_000;

/// Narrowest uniform range (`high − low`): far below any range of a physical quantity in SI
/// units (a nanometre is 1e-9 m), far above f64's underflow. Narrower, every draw is `low`
/// to within it: a constant in all but name (`high` = 5e-324 over `low` = 0 was taken).
pub const MIN_UNIFORM_WIDTH: f64 = 1e-100;

/// Largest ratio of the largest choice weight to a positive one: a weight smaller than that
/// would be drawn less than once in 10¹⁵ samples (far beyond any sweep's `MAX_SAMPLES`), or
/// not at all once lost in the running sum the draw uses (0.4 beside 1e300 was).
pub const MAX_WEIGHT_RATIO: f64 = 1e15;

/// How many standard deviations out a normal's or log-normal's draws are taken to reach
/// when checking that they stay finite.
const DRAW_SIGMAS: f64 = 10.0;

/// A number for a message.
fn r(x: f64) -> antisway_model::Readable {
    antisway_model::Readable(x, None)
}

/// Least probability a truncated normal's [min, max] must hold: redrawing then fails 100 000
/// times in a row with probability below e^-100 (see `sample::draw_one`).
const MIN_TRUNCATED_MASS: f64 = 1e-3;

/// P(lo ≤ X ≤ hi) for X ~ N(mean, std²) (std > 0), by erfc so that a tail's mass is not lost
/// to cancellation.
fn normal_mass(lo: f64, hi: f64, mean: f64, std: f64) -> f64 {
    let z = |x: f64| (x - mean) / (std * core::f64::consts::SQRT_2);
    // Φ(b) − Φ(a) = (erfc(a) − erfc(b)) / 2 with a, b in units of √2·std.
    0.5 * (libm::erfc(z(lo)) - libm::erfc(z(hi)))
}

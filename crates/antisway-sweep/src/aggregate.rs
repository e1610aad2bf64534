//! Statistics over a sweep's runs: quantiles of peak |δ| and the rate of safety-limit
//! crossings with a Wilson score interval.

use serde::{Deserialize, Serialize};

use crate::record::Record;
use crate::spec::{Safety, SweepSpec};

/// z for a two-sided 95 % interval (the 0.975 quantile of the standard normal).
const Z95: f64 = 1.959_963_984_540_054;

/// Quantile `q` (0..=1) of sorted data by linear interpolation between order statistics
/// (Hyndman & Fan's type 7, numpy's default). None for empty data.
pub fn quantile_sorted(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let h = (sorted.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// The Wilson score interval for `k` successes in `n` trials at 95 % confidence.
pub fn wilson95(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = Z95 * Z95;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = Z95 / denom * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    // At k = 0 (k = n) the bound is exactly 0 (1); computing it would leave rounding residue.
    let lo = if k == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// Order statistics of one metric.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Quantiles {
    pub p50: f64,
    pub p90: f64,
    pub p95: f64,
    pub p99: f64,
    pub max: f64,
    pub mean: f64,
}

impl Quantiles {
    /// None for empty data.
    pub fn of(values: &[f64]) -> Option<Quantiles> {
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        Some(Quantiles {
            p50: quantile_sorted(&v, 0.50)?,
            p90: quantile_sorted(&v, 0.90)?,
            p95: quantile_sorted(&v, 0.95)?,
            p99: quantile_sorted(&v, 0.99)?,
            max: *v.last()?,
            // Summed in sorted order so the mean does not depend on the order of the runs.
            mean: v.iter().sum::<f64>() / v.len() as f64,
        })
    }
}

/// The statistics of one controller over the sweep.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ControllerAggregate {
    pub controller: String,
    pub runs: u64,
    pub peak_offset_mm: Quantiles,
    pub max_swing_angle_deg: Quantiles,
    pub limit_crossings: u64,
    pub limit_crossing_rate: f64,
    /// 95 % Wilson score interval of the limit-crossing rate.
    pub limit_crossing_rate_ci95: [f64; 2],
    /// Runs with at least one plant step whose friction events the simulator could not
    /// all locate (`unresolved_events` > 0 in `samples.csv`): their metrics are less
    /// exact than the rest. 0 in a healthy sweep. (Absent in files written before the
    /// field existed: read as 0.)
    #[serde(default)]
    pub runs_with_unresolved_events: u64,
}

/// `aggregate.json`.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Aggregate {
    pub samples: u64,
    pub seed: u64,
    pub safety: Safety,
    /// How the quantiles are defined.
    pub quantile_definition: String,
    pub controllers: Vec<ControllerAggregate>,
}

/// Aggregates records (any order) per controller, in the spec's controller order.
pub fn aggregate(spec: &SweepSpec, records: &[Record]) -> Aggregate {
    let controllers = spec
        .controllers
        .iter()
        .filter_map(|c| {
            let mine: Vec<&Record> = records.iter().filter(|r| &r.controller == c).collect();
            let peaks: Vec<f64> = mine.iter().map(|r| r.peak_offset_mm).collect();
            let swings: Vec<f64> = mine.iter().map(|r| r.max_swing_angle_deg).collect();
            let runs = mine.len() as u64;
            let k = mine.iter().filter(|r| r.limit_crossed).count() as u64;
            let (lo, hi) = wilson95(k, runs);
            let unresolved = mine.iter().filter(|r| r.unresolved_events > 0).count() as u64;
            Some(ControllerAggregate {
                controller: c.clone(),
                runs,
                peak_offset_mm: Quantiles::of(&peaks)?,
                max_swing_angle_deg: Quantiles::of(&swings)?,
                limit_crossings: k,
                limit_crossing_rate: k as f64 / runs as f64,
                limit_crossing_rate_ci95: [lo, hi],
                runs_with_unresolved_events: unresolved,
            })
        })
        .collect();
    Aggregate {
        samples: spec.samples,
        seed: spec.seed,
        safety: spec.safety.clone(),
        quantile_definition: "linear interpolation between order statistics (Hyndman-Fan type 7)"
            .into(),
        controllers,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile_sorted(&v, 0.5), Some(3.0));
        assert_eq!(quantile_sorted(&v, 0.9), Some(4.6));
        assert_eq!(quantile_sorted(&v, 1.0), Some(5.0));
        assert_eq!(quantile_sorted(&[], 0.5), None);
        assert_eq!(quantile_sorted(&[7.0], 0.99), Some(7.0));
    }

    #[test]
    fn wilson_interval_matches_textbook_values() {
        // 10 of 100: Wilson 95 % interval is [0.0552, 0.1744] (worked by hand from the formula).
        let (lo, hi) = wilson95(10, 100);
        assert!((lo - 0.0552).abs() < 1e-4, "{lo}");
        assert!((hi - 0.1744).abs() < 1e-4, "{hi}");
        // Zero successes still give a non-zero upper bound (about 3.8 % for n = 100).
        let (lo, hi) = wilson95(0, 100);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.0370).abs() < 1e-3, "{hi}");
    }

    #[test]
    fn runs_with_unresolved_events_are_counted_per_controller() {
        let spec = SweepSpec::from_toml(
            "scenario = \"toy\"\ncontrollers = [\"a\", \"b\"]\nsamples = 3\nseed = 1\n",
            &[],
        )
        .unwrap();
        let record = |sample: u64, controller: &str, unresolved: u64| Record {
            sample,
            controller: controller.into(),
            simulation_seed: sample,
            parameters: vec![],
            peak_offset_mm: 1.0 + sample as f64,
            std_offset_mm: 0.5,
            max_swing_angle_deg: 0.1,
            slip_events: 2,
            peak_joint_speed_deg_s: 3.0,
            limit_crossed: false,
            unresolved_events: unresolved,
        };
        let records = [
            record(0, "a", 0),
            record(0, "b", 2),
            record(1, "a", 0),
            record(1, "b", 0),
            record(2, "a", 1),
            record(2, "b", 5),
        ];
        let a = aggregate(&spec, &records);
        let counts: Vec<u64> = a
            .controllers
            .iter()
            .map(|c| c.runs_with_unresolved_events)
            .collect();
        assert_eq!(counts, [1, 2]);
    }

    #[test]
    fn an_aggregate_without_the_unresolved_field_reads_as_zero() {
        let text = r#"{"controller": "a", "runs": 1,
            "peak_offset_mm": {"p50": 1, "p90": 1, "p95": 1, "p99": 1, "max": 1, "mean": 1},
            "max_swing_angle_deg": {"p50": 1, "p90": 1, "p95": 1, "p99": 1, "max": 1, "mean": 1},
            "limit_crossings": 0, "limit_crossing_rate": 0, "limit_crossing_rate_ci95": [0, 1]}"#;
        let c: ControllerAggregate = serde_json::from_str(text).unwrap();
        assert_eq!(c.runs_with_unresolved_events, 0);
    }
}

//! Statistics over a sweep's runs: quantiles of peak |δ|, the rate of safety-limit
//! crossings with a Wilson score interval, and how strongly each sampled parameter drives
//! peak |δ| (Spearman's rank correlation).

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

/// Spearman's rank correlation of `x` and `y` (equal lengths): Pearson's correlation of
/// their ranks, tied values taking the mean of the ranks they span. It measures how
/// monotonically y follows x, whatever the scales (a parameter in N·m or rad, a peak that
/// saturates at a joint stop). None with fewer than three pairs or when either side is
/// constant (the correlation is undefined).
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 3 {
        return None;
    }
    let (rx, ry) = (ranks(x), ranks(y));
    // The ranks' mean is (n + 1)/2 exactly; sums in the data's order.
    let mean = (x.len() as f64 + 1.0) / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in rx.iter().zip(&ry) {
        let (da, db) = (a - mean, b - mean);
        sxy += da * db;
        sxx += da * da;
        syy += db * db;
    }
    if sxx == 0.0 || syy == 0.0 {
        return None;
    }
    Some((sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0))
}

/// Ranks 1…n of `v` (by `f64::total_cmp`), ties given the mean of their ranks.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]].total_cmp(&v[order[i]]).is_eq() {
            j += 1;
        }
        // Positions i..=j hold equal values: ranks i+1 ..= j+1, mean (i + j)/2 + 1.
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = rank;
        }
        i = j + 1;
    }
    r
}

/// How strongly one sampled parameter drives a controller's peak |δ| over the sweep.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ParameterCorrelation {
    pub parameter: String,
    /// Spearman's ρ of the parameter and peak |δ| over the controller's runs: +1 when the
    /// peak always grows with the parameter, −1 when it always falls, ≈ 0 when it does not
    /// follow it. null when undefined (a constant column).
    pub spearman: Option<f64>,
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
    /// For each numeric sampled parameter (in `samples.csv` order; worded ones such as
    /// `wind_side` are left out), its rank correlation with peak |δ|. (Absent in files
    /// written before the field existed: read as empty.)
    #[serde(default)]
    pub peak_offset_rank_correlation: Vec<ParameterCorrelation>,
    /// For a whole crossing (both arms): each arm's crossing on its own. Absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phases: Option<PhaseAggregate>,
}

impl ControllerAggregate {
    /// The parameters with a rank correlation, strongest |ρ| first (the order `sweep` prints
    /// them in; a parameter without one, e.g. held constant, is left out).
    pub fn strongest_correlations(&self) -> Vec<(&str, f64)> {
        let mut r: Vec<(&str, f64)> = self
            .peak_offset_rank_correlation
            .iter()
            .filter_map(|p| Some((p.parameter.as_str(), p.spearman?)))
            .collect();
        r.sort_by(|x, y| y.1.abs().total_cmp(&x.1.abs()));
        r
    }
}

/// Peak |δ| of each arm's crossing, for a sweep of whole crossings.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PhaseAggregate {
    pub rear_phase_peak_offset_mm: Quantiles,
    pub forearm_phase_peak_offset_mm: Quantiles,
    /// Runs whose peak over the whole crossing came in the forearm's crossing (a tie counts
    /// for the rear arm's, which comes first).
    pub runs_peaking_in_forearm_phase: u64,
}

impl PhaseAggregate {
    /// None unless every run has its phase peaks.
    fn of(runs: &[&Record]) -> Option<PhaseAggregate> {
        let phases: Option<Vec<[f64; 2]>> = runs.iter().map(|r| r.phase_peaks_mm).collect();
        let phases = phases?;
        let rear: Vec<f64> = phases.iter().map(|p| p[0]).collect();
        let forearm: Vec<f64> = phases.iter().map(|p| p[1]).collect();
        Some(PhaseAggregate {
            rear_phase_peak_offset_mm: Quantiles::of(&rear)?,
            forearm_phase_peak_offset_mm: Quantiles::of(&forearm)?,
            runs_peaking_in_forearm_phase: phases.iter().filter(|p| p[1] > p[0]).count() as u64,
        })
    }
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
    /// Every pair of controllers (in the spec's order, each once) compared sample by sample
    /// on peak |δ| (`crate::paired`). (Absent in files written before the field existed.)
    #[serde(default)]
    pub paired: Vec<crate::paired::PairedComparison>,
}

/// Aggregates records (any order) per controller, in the spec's controller order.
pub fn aggregate(spec: &SweepSpec, records: &[Record]) -> Aggregate {
    let header = crate::run::header(spec);
    let controllers = spec
        .controllers
        .iter()
        .filter_map(|c| {
            let mut mine: Vec<&Record> = records.iter().filter(|r| &r.controller == c).collect();
            // In sample order, so that the sums below do not depend on the runs' order.
            mine.sort_by_key(|r| r.sample);
            let peaks: Vec<f64> = mine.iter().map(|r| r.peak_offset_mm).collect();
            let swings: Vec<f64> = mine.iter().map(|r| r.max_swing_angle_deg).collect();
            let runs = mine.len() as u64;
            let k = mine.iter().filter(|r| r.limit_crossed).count() as u64;
            let (lo, hi) = wilson95(k, runs);
            let unresolved = mine.iter().filter(|r| r.unresolved_events > 0).count() as u64;
            let correlation = header
                .parameters
                .iter()
                .filter_map(|name| {
                    let x: Option<Vec<f64>> =
                        mine.iter().map(|r| r.parameter(&header, name)).collect();
                    Some(ParameterCorrelation {
                        parameter: name.clone(),
                        spearman: spearman(&x?, &peaks),
                    })
                })
                .collect();
            Some(ControllerAggregate {
                controller: c.clone(),
                runs,
                peak_offset_mm: Quantiles::of(&peaks)?,
                max_swing_angle_deg: Quantiles::of(&swings)?,
                limit_crossings: k,
                limit_crossing_rate: k as f64 / runs as f64,
                limit_crossing_rate_ci95: [lo, hi],
                runs_with_unresolved_events: unresolved,
                peak_offset_rank_correlation: correlation,
                phases: PhaseAggregate::of(&mine),
            })
        })
        .collect();
    // (sample, peak) per controller in sample order, for the paired comparisons.
    let peaks: Vec<(&String, Vec<(u64, f64)>)> = spec
        .controllers
        .iter()
        .map(|c| {
            let mut p: Vec<(u64, f64)> = records
                .iter()
                .filter(|r| &r.controller == c)
                .map(|r| (r.sample, r.peak_offset_mm))
                .collect();
            p.sort_by_key(|x| x.0);
            (c, p)
        })
        .collect();
    let mut paired = Vec::new();
    for (i, (a, pa)) in peaks.iter().enumerate() {
        for (b, pb) in &peaks[i + 1..] {
            paired.extend(crate::paired::compare(a, b, pa, pb));
        }
    }
    Aggregate {
        samples: spec.samples,
        seed: spec.seed,
        safety: spec.safety.clone(),
        quantile_definition: "linear interpolation between order statistics (Hyndman-Fan type 7)"
            .into(),
        controllers,
        paired,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run of `controller` on `sample` peaking at `peak` mm; the rest fixed (tests set
    /// what they look at with struct update syntax).
    fn run_record(sample: u64, controller: &str, peak: f64) -> Record {
        Record {
            sample,
            controller: controller.into(),
            simulation_seed: sample,
            parameters: vec![],
            peak_offset_mm: peak,
            std_offset_mm: 0.5,
            max_swing_angle_deg: 0.1,
            slip_events: 2,
            peak_joint_speed_deg_s: 3.0,
            limit_crossed: false,
            unresolved_events: 0,
            phase_peaks_mm: None,
        }
    }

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
            unresolved_events: unresolved,
            ..run_record(sample, controller, 1.0 + sample as f64)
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
        // Their peaks are equal sample by sample: three ties, nothing to test.
        let p = &a.paired[0];
        assert_eq!((p.controller.as_str(), p.against.as_str()), ("a", "b"));
        assert_eq!((p.samples, p.lower, p.higher, p.ties), (3, 0, 0, 3));
        assert_eq!(p.sign_test_p, 1.0);
    }

    /// Every pair once, in the spec's order, matched by sample whatever the records' order.
    #[test]
    fn the_paired_comparisons_cover_every_pair() {
        let spec = SweepSpec::from_toml(
            "scenario = \"toy\"\ncontrollers = [\"a\", \"b\", \"c\"]\nsamples = 10\nseed = 1\n",
            &[],
        )
        .unwrap();
        let record = run_record;
        // a is 1 mm below b on 9 samples and 1 mm above on one; c is b + 10.
        let mut records = Vec::new();
        for k in (0..10).rev() {
            let b = 5.0 + k as f64;
            records.push(record(k, "a", if k == 3 { b + 1.0 } else { b - 1.0 }));
            records.push(record(k, "c", b + 10.0));
            records.push(record(k, "b", b));
        }
        let a = aggregate(&spec, &records);
        let pairs: Vec<(&str, &str)> = a
            .paired
            .iter()
            .map(|p| (p.controller.as_str(), p.against.as_str()))
            .collect();
        assert_eq!(pairs, [("a", "b"), ("a", "c"), ("b", "c")]);
        let ab = &a.paired[0];
        assert_eq!((ab.lower, ab.higher, ab.ties), (9, 1, 0));
        assert_eq!(ab.median_difference_mm, -1.0);
        assert_eq!(ab.median_difference_ci95_mm, Some([-1.0, -1.0]));
        assert!((ab.sign_test_p - 22.0 / 1024.0).abs() < 1e-15);
        assert_eq!(a.paired[2].median_difference_mm, -10.0);
    }

    #[test]
    fn spearman_is_the_rank_correlation() {
        // Monotone either way: ±1, whatever the scale.
        let x = [0.1, 0.5, 0.7, 2.0, 9.0];
        let up: Vec<f64> = x.iter().map(|v| v * v * v).collect();
        let down: Vec<f64> = x.iter().map(|v| -v.exp()).collect();
        assert_eq!(spearman(&x, &up), Some(1.0));
        assert_eq!(spearman(&x, &down), Some(-1.0));
        // n = 3, ranks (1, 2, 3) and (1, 3, 2): ρ = 1 − 6·Σd²/(n(n² − 1)) = 1 − 6·2/24 = 0.5.
        let r = spearman(&[1.0, 2.0, 3.0], &[10.0, 30.0, 20.0]).unwrap();
        assert!((r - 0.5).abs() < 1e-15, "{r}");
        // Ties take their mean rank: y ranks (1, 2.5, 2.5, 4) against (1, 2, 3, 4); about
        // the mean 2.5, Σ dx·dy = 4.5, Σ dx² = 5, Σ dy² = 4.5, so ρ = 4.5 / √(5 · 4.5) ≈ 0.9487.
        let r = spearman(&[1.0, 2.0, 3.0, 4.0], &[1.0, 5.0, 5.0, 9.0]).unwrap();
        assert!((r - 4.5 / (5.0f64 * 4.5).sqrt()).abs() < 1e-15, "{r}");
        // Undefined: a constant side, or too few pairs.
        assert_eq!(spearman(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]), None);
        assert_eq!(spearman(&[1.0, 2.0], &[1.0, 2.0]), None);
    }

    #[test]
    fn each_numeric_parameter_gets_its_correlation() {
        let spec = SweepSpec::from_toml(
            "scenario = \"toy\"\ncontrollers = [\"a\"]\nsamples = 4\nseed = 1\n\
             [parameters]\nforce = { dist = \"uniform\", low = 0.0, high = 1.0 }\n\
             side = { dist = \"choice\", values = [\"tail\", \"head\"] }\n",
            &["force".to_string(), "side".to_string()],
        )
        .unwrap();
        let record = |sample: u64, force: f64, peak: f64| Record {
            // Header order is the parameters' (sorted) order: force, side.
            parameters: vec![force.to_string(), "tail".into()],
            ..run_record(sample, "a", peak)
        };
        // The peak falls as the force grows; runs given out of sample order.
        let records = [
            record(2, 0.7, 1.0),
            record(0, 0.1, 9.0),
            record(3, 0.9, 0.5),
            record(1, 0.4, 3.0),
        ];
        let a = aggregate(&spec, &records);
        let c = &a.controllers[0].peak_offset_rank_correlation;
        assert_eq!(
            c,
            &[ParameterCorrelation {
                parameter: "force".into(),
                spearman: Some(-1.0)
            }]
        );
    }

    #[test]
    fn an_aggregate_without_the_unresolved_field_reads_as_zero() {
        let text = r#"{"controller": "a", "runs": 1,
            "peak_offset_mm": {"p50": 1, "p90": 1, "p95": 1, "p99": 1, "max": 1, "mean": 1},
            "max_swing_angle_deg": {"p50": 1, "p90": 1, "p95": 1, "p99": 1, "max": 1, "mean": 1},
            "limit_crossings": 0, "limit_crossing_rate": 0, "limit_crossing_rate_ci95": [0, 1]}"#;
        let c: ControllerAggregate = serde_json::from_str(text).unwrap();
        assert_eq!(c.runs_with_unresolved_events, 0);
        assert!(c.peak_offset_rank_correlation.is_empty());
    }

    /// A whole crossing's runs give each arm's quantiles and the runs that peaked in the
    /// forearm's crossing; one run without phase peaks leaves the phases out.
    #[test]
    fn phases_are_aggregated_when_every_run_has_them() {
        let record = |sample: u64, phases: Option<[f64; 2]>| Record {
            phase_peaks_mm: phases,
            ..run_record(sample, "a", phases.map_or(1.0, |p| p[0].max(p[1])))
        };
        let runs = [
            record(0, Some([1.0, 2.0])),
            record(1, Some([3.0, 1.0])),
            record(2, Some([2.0, 2.0])),
        ];
        let mine: Vec<&Record> = runs.iter().collect();
        let p = PhaseAggregate::of(&mine).unwrap();
        assert_eq!(p.runs_peaking_in_forearm_phase, 1);
        assert_eq!(p.rear_phase_peak_offset_mm.p50, 2.0);
        assert_eq!(p.rear_phase_peak_offset_mm.max, 3.0);
        assert_eq!(p.forearm_phase_peak_offset_mm.p50, 2.0);
        assert_eq!(p.forearm_phase_peak_offset_mm.max, 2.0);
        let mixed = [record(0, Some([1.0, 2.0])), record(1, None)];
        let mine: Vec<&Record> = mixed.iter().collect();
        assert_eq!(PhaseAggregate::of(&mine), None);
    }
}

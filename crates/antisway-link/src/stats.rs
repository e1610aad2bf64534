//! Small summaries of timing samples (loop periods, latencies) for the run reports.

use serde::Serialize;

/// Percentiles of a set of durations, in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TimingSummary {
    /// Number of samples.
    pub count: usize,
    /// Median (ms).
    pub p50_ms: f64,
    /// 99th percentile (ms).
    pub p99_ms: f64,
    /// Largest (ms).
    pub max_ms: f64,
    /// Mean (ms).
    pub mean_ms: f64,
}

impl TimingSummary {
    /// Summarises the finite ones of `samples` given in seconds (nearest-rank percentiles);
    /// none: all zero.
    pub fn from_seconds(samples: &[f64]) -> Self {
        let mut s: Vec<f64> = samples.iter().copied().filter(|x| x.is_finite()).collect();
        // (Tested after the filter: none finite made the rank's clamp(1, 0) panic.)
        if s.is_empty() {
            return TimingSummary::default();
        }
        s.sort_by(f64::total_cmp);
        let rank = |p: f64| {
            let k = ((p * s.len() as f64).ceil() as usize).clamp(1, s.len());
            s[k - 1] * 1e3
        };
        TimingSummary {
            count: s.len(),
            p50_ms: rank(0.50),
            p99_ms: rank(0.99),
            max_ms: s.last().copied().unwrap_or(0.0) * 1e3,
            mean_ms: s.iter().sum::<f64>() / s.len() as f64 * 1e3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_by_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(|i| i as f64 * 1e-3).collect();
        let s = TimingSummary::from_seconds(&v);
        assert_eq!(s.count, 100);
        assert!((s.p50_ms - 50.0).abs() < 1e-9);
        assert!((s.p99_ms - 99.0).abs() < 1e-9);
        assert!((s.max_ms - 100.0).abs() < 1e-9);
        assert!((s.mean_ms - 50.5).abs() < 1e-9);
        assert_eq!(TimingSummary::from_seconds(&[]).count, 0);
        let none_finite = TimingSummary::from_seconds(&[f64::NAN, f64::INFINITY]);
        assert_eq!(none_finite, TimingSummary::default());
    }
}

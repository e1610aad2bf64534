//! Two controllers compared sample by sample. Every controller of a sweep meets the same
//! sampled scenarios, turbulence and sensor noise (common random numbers), so the question
//! "is A better than B?" is answered on the paired differences of peak |δ|, not by
//! comparing two quantiles that each carry their own sampling noise: how often A's peak is
//! the lower, the median difference with a distribution-free 95 % interval, and the exact
//! two-sided sign test.
//!
//! Written here rather than taken from a statistics crate: it is twenty lines of binomial
//! arithmetic (in logarithms, so that 10⁵ samples do not underflow), and it must give the
//! same bits on every machine for a merged sweep to equal an unsharded one.

use serde::{Deserialize, Serialize};

/// How `controller` compares with `against` over the samples both ran.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PairedComparison {
    pub controller: String,
    pub against: String,
    /// Samples both ran.
    pub samples: u64,
    /// Samples where `controller`'s peak |δ| was lower, higher, the same.
    pub lower: u64,
    pub higher: u64,
    pub ties: u64,
    /// Median over the samples of (controller's peak − against's peak), mm.
    pub median_difference_mm: f64,
    /// Distribution-free 95 % interval of that median (order statistics of the differences;
    /// at least 95 % coverage), mm. null with fewer than 6 samples (no such interval).
    pub median_difference_ci95_mm: Option<[f64; 2]>,
    /// Two-sided exact sign test of "lower and higher are equally likely" (ties left out).
    pub sign_test_p: f64,
}

/// ln P(X ≤ k) for X ~ Binomial(n, ½), k ≤ n.
fn ln_binomial_cdf_half(n: u64, k: u64) -> f64 {
    // ln C(n, i) by the ratio C(n, i+1) = C(n, i)·(n − i)/(i + 1), summed by log-sum-exp.
    let mut term = 0.0f64;
    let mut terms = Vec::with_capacity(k as usize + 1);
    for i in 0..=k {
        terms.push(term);
        if i < n {
            term += ((n - i) as f64).ln() - ((i + 1) as f64).ln();
        }
    }
    let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let sum: f64 = terms.iter().map(|t| (t - top).exp()).sum();
    top + sum.ln() - n as f64 * std::f64::consts::LN_2
}

/// Two-sided exact sign test: `a` successes against `b` failures, p = ½ each.
pub fn sign_test(a: u64, b: u64) -> f64 {
    let n = a + b;
    if n == 0 {
        return 1.0;
    }
    (2.0 * ln_binomial_cdf_half(n, a.min(b)).exp()).min(1.0)
}

/// 1-based ranks (l, n + 1 − l) of the order statistics that bound the median of n values
/// with at least 95 % confidence: the largest l with P(Bin(n, ½) ≤ l − 1) ≤ 0.025. None when
/// even the extremes give less (n < 6).
pub fn median_interval_ranks(n: u64) -> Option<(u64, u64)> {
    // P(X ≤ l) grown term by term: ln C(n, l) − n ln 2 for the probability of X = l.
    let ln_half_n = n as f64 * std::f64::consts::LN_2;
    let (mut ln_choose, mut ln_cdf) = (0.0f64, f64::NEG_INFINITY);
    let mut l = 0;
    while l < n / 2 {
        let ln_p = ln_choose - ln_half_n;
        let top = ln_cdf.max(ln_p);
        ln_cdf = top + ((ln_cdf - top).exp() + (ln_p - top).exp()).ln();
        if ln_cdf > 0.025f64.ln() {
            break;
        }
        ln_choose += ((n - l) as f64).ln() - ((l + 1) as f64).ln();
        l += 1;
    }
    (l >= 1).then(|| (l, n + 1 - l))
}

/// Compares two controllers' peaks on the same samples, given as (sample, peak mm) sorted
/// by sample; None when they share no sample.
pub fn compare(
    controller: &str,
    against: &str,
    mine: &[(u64, f64)],
    theirs: &[(u64, f64)],
) -> Option<PairedComparison> {
    let mut diffs = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < mine.len() && j < theirs.len() {
        match mine[i].0.cmp(&theirs[j].0) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                diffs.push(mine[i].1 - theirs[j].1);
                i += 1;
                j += 1;
            }
        }
    }
    if diffs.is_empty() {
        return None;
    }
    let lower = diffs.iter().filter(|d| **d < 0.0).count() as u64;
    let higher = diffs.iter().filter(|d| **d > 0.0).count() as u64;
    let n = diffs.len() as u64;
    diffs.sort_by(f64::total_cmp);
    let median = crate::aggregate::quantile_sorted(&diffs, 0.5)?;
    let ci = median_interval_ranks(n).map(|(l, u)| [diffs[l as usize - 1], diffs[u as usize - 1]]);
    Some(PairedComparison {
        controller: controller.to_string(),
        against: against.to_string(),
        samples: n,
        lower,
        higher,
        ties: n - lower - higher,
        median_difference_mm: median,
        median_difference_ci95_mm: ci,
        sign_test_p: sign_test(lower, higher),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sign_test_is_the_exact_binomial_tail() {
        // 9 of 10 one way: 2·(1 + 10)/1024.
        assert!((sign_test(9, 1) - 22.0 / 1024.0).abs() < 1e-15);
        assert!((sign_test(1, 9) - 22.0 / 1024.0).abs() < 1e-15);
        // Balanced: p = 1; nothing to test: 1.
        assert_eq!(sign_test(5, 5), 1.0);
        assert_eq!(sign_test(0, 0), 1.0);
        // All 20 one way: 2/2²⁰.
        assert!((sign_test(20, 0) - 2.0 / 1_048_576.0).abs() < 1e-18);
        // 10⁵ samples do not underflow to NaN (the tail is tiny but a number).
        let p = sign_test(50_800, 49_200);
        assert!(p > 0.0 && p < 1e-6, "{p}");
    }

    #[test]
    fn the_median_interval_has_the_tabulated_ranks() {
        // The usual tables: n = 6 → (1, 6), n = 10 → (2, 9), n = 20 → (6, 15), n = 100 → (40, 61).
        assert_eq!(median_interval_ranks(5), None);
        assert_eq!(median_interval_ranks(6), Some((1, 6)));
        assert_eq!(median_interval_ranks(10), Some((2, 9)));
        assert_eq!(median_interval_ranks(20), Some((6, 15)));
        assert_eq!(median_interval_ranks(100), Some((40, 61)));
    }

    #[test]
    fn pairs_are_matched_by_sample() {
        let a = [(0, 1.0), (1, 2.0), (2, 3.0), (4, 1.0)];
        let b = [(0, 2.0), (1, 2.0), (3, 9.0), (4, 0.5)];
        let c = compare("a", "b", &a, &b).unwrap();
        assert_eq!((c.samples, c.lower, c.higher, c.ties), (3, 1, 1, 1));
        assert_eq!(c.median_difference_mm, 0.0);
        assert_eq!(c.median_difference_ci95_mm, None);
        assert_eq!(compare("a", "b", &a[..1], &b[2..3]), None);
    }
}

//! A row of `antisway simulate`'s comparison (several `--controller`s) as the docs print it,
//! whitespace squeezed: shared by the docs tests that quote such a table (antisway-sim's and
//! antisway-experiments' workflow test, which includes this file by path).

use antisway_sim::Summary;

/// `label`, then peak |δ| (mm), its time (s), min, max and std of δ (mm), peak |ω| (rad/s) and
/// breakaways, at the precisions `print_comparison` (crates/antisway/src/cmd/compare.rs) uses.
pub fn compare_row(label: &str, s: &Summary) -> String {
    format!(
        "{label} {:.3} {:.2} {:.3} {:.3} {:.3} {:.4} {}",
        s.peak_offset_mm,
        s.peak_time_s,
        s.min_offset_mm,
        s.max_offset_mm,
        s.std_offset_mm,
        s.peak_forearm_speed,
        s.counters.breakaways
    )
}

//! Wall time of each run of the study alone (not criterion: one pass, printed), to see where
//! `reproduce` spends its time: `cargo bench -p antisway-experiments --bench per_run`.
use antisway_experiments::controllers::build_controller;
use antisway_experiments::reproduce::case_model;
use antisway_experiments::{builtin_controllers, cases::PAPER_CASES};
fn main() {
    for case in PAPER_CASES {
        let m = case_model(&case).unwrap();
        for c in builtin_controllers() {
            let mut ctl = build_controller(&c, &m, std::path::Path::new("controllers")).unwrap();
            let t = std::time::Instant::now();
            let r = antisway_sim::run(&m, &mut ctl, false);
            println!(
                "{:22} {:28} {:8.1} ms  peak {:.3} mm",
                case.scenario,
                c.display_name(),
                t.elapsed().as_secs_f64() * 1e3,
                r.summary.peak_offset_mm
            );
        }
    }
}

//! One whole crossing of a built-in scenario, for instruction counts that do not move with
//! the machine's load:
//!
//! ```text
//! cargo build --release -p antisway-sim --example one_crossing
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/one_crossing paper-tail 1
//! ```
//!
//! Arguments: scenario name (default `paper-tail`), number of runs (default 1; run it with 0
//! and 1 and subtract to remove the model build).

use antisway_sim::{builtin, calibrate::HoldStill, run, Scenario};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper-tail".into());
    let n: usize = args.next().map(|s| s.parse().expect("runs")).unwrap_or(1);
    let text = builtin::scenario_text(&name).expect("a built-in scenario name");
    let model = Scenario::from_toml_str(text).unwrap().build().unwrap();
    let mut peak = 0.0;
    for _ in 0..n {
        peak += run(&model, &mut HoldStill, false).summary.peak_offset_mm;
    }
    println!("{name}: {n} runs, peak sum {peak:.9} mm");
}

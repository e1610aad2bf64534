//! One whole crossing of a built-in scenario, for instruction counts that do not move with
//! the machine's load:
//!
//! ```text
//! cargo build --release -p antisway-sim --example one_crossing
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null \
//!     target/release/examples/one_crossing paper-tail 1
//! ```
//!
//! Arguments: scenario name or file (default `paper-tail`), number of runs (default 1; run it with 0
//! and 1 and subtract to remove the model build), controller kind (default none: the joint
//! held still; or any `antisway_control::ControllerKind` name with its default settings,
//! e.g. `pid`; fuzzy kinds with the exact engine of their built-in rules), `fuzzy-pid-table`
//! (the paper's fuzzy PID with the sweeps' 401 × 401 gain table), or `pid-delayed`, a
//! diagnostic: the PID fed the previous control instant's measurement, which takes its
//! δ → ω arithmetic off the loop's chain of dependent operations (the time then tells how much
//! that chain costs; the results are those of a different loop). A scenario name ending in
//! `+noisy` (e.g. `paper-calm+noisy`) gets a noisy, biased angle sensor (σ 0.5 mrad, bias
//! 0.3 mrad), as the benchmark's "noisy sensor" row: a sweep's controlled crossings look like it.

use antisway_control::{
    build, build_tabulated, BuildParts, Command, Controller, ControllerConfig, ControllerKind,
    EngineSchedule, Measurement, SharedTables,
};
use antisway_sim::{builtin, calibrate::HoldStill, run, Scenario};

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "paper-tail".into());
    let n: usize = args.next().map(|s| s.parse().expect("runs")).unwrap_or(1);
    let (base, noisy) = match name.strip_suffix("+noisy") {
        Some(b) => (b, true),
        None => (name.as_str(), false),
    };
    let text = match builtin::scenario_text(base) {
        Some(t) => t.to_string(),
        None => std::fs::read_to_string(base).expect("a built-in scenario name or a file"),
    };
    let mut scenario = Scenario::from_toml_str(&text).unwrap();
    if noisy {
        scenario.sensor.noise_std = 0.0005;
        scenario.sensor.bias = 0.0003;
    }
    let model = scenario.build().unwrap();
    let mut controller: Box<dyn Controller> = match args.next() {
        None => Box::new(HoldStill),
        Some(kind) if kind == "pid-delayed" => {
            let cfg = ControllerConfig::of_kind(ControllerKind::Pid);
            let pid = build(
                &cfg,
                model.joint_limits(),
                model.control_period,
                BuildParts::default(),
            )
            .expect("a PID with its default settings");
            Box::new(Delayed {
                inner: pid,
                previous: None,
            })
        }
        // The paper's fuzzy PID with its 401 × 401 gain table, as the sweeps run it.
        Some(kind) if kind == "fuzzy-pid-table" => {
            let cfg = ControllerConfig::of_kind(ControllerKind::FuzzyPid);
            let (table, _) = SharedTables::gain_table(&cfg, None, 401)
                .expect("the built-in rules tabulate")
                .expect("a fuzzy PID has a schedule");
            let tables = SharedTables {
                gains: Some(std::sync::Arc::new(table)),
                balance: None,
            };
            build_tabulated(
                &cfg,
                model.joint_limits(),
                model.control_period,
                &tables,
                None,
            )
            .expect("a controller with its default settings")
        }
        Some(kind) => {
            let kind = ControllerKind::from_name(&kind).expect("a controller kind");
            let cfg = ControllerConfig::of_kind(kind);
            // Fuzzy kinds get the exact engine of their built-in rules.
            let parts = BuildParts {
                schedule: kind.needs_schedule().then(|| {
                    Box::new(EngineSchedule::builtin(&cfg.fuzzy.rules).expect("built-in rules"))
                        as Box<dyn antisway_control::GainSchedule + Send>
                }),
                ..BuildParts::default()
            };
            build(&cfg, model.joint_limits(), model.control_period, parts)
                .expect("a controller with its default settings")
        }
    };
    let mut peak = 0.0;
    let mut counters = None;
    for _ in 0..n {
        let r = run(&model, controller.as_mut(), false);
        peak += r.summary.peak_offset_mm;
        counters = Some(r.summary.counters);
    }
    println!("{name}: {n} runs, peak sum {peak:.9} mm, last run's counters {counters:?}");
}

/// A controller stepped with the previous control instant's measurement (the first instant's
/// at the start): see `pid-delayed` above.
struct Delayed {
    inner: Box<dyn Controller + Send>,
    previous: Option<Measurement>,
}

impl Controller for Delayed {
    fn step(&mut self, m: &Measurement) -> Command {
        let used = self.previous.replace(*m).unwrap_or(*m);
        self.inner.step(&used)
    }
    fn reset(&mut self) {
        self.previous = None;
        self.inner.reset();
    }
}

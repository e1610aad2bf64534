//! The figures docs/firmware.md and README.md quote from the emulated board's run, made from
//! what the firmware printed (firmware/board-m4/src/main.rs): its calibration line
//! (`instructions-per-tick`), the step lines of each case, and each case's `cost` line (the
//! emulated instructions of the build and, per step, of its 4 000 steps). Every figure is
//! formatted at the precision the doc prints it at and looked for with `Doc::says`.
use antisway_testkit::{grouped, workspace_root, Doc};

/// The part the docs time a step on: a Cortex-M4F at 168 MHz, at one cycle per instruction
/// (a lower bound: loads, branches and divides take more).
const CLOCK_HZ: f64 = 168e6;
/// The control period the docs compare a step with (1 kHz).
const PERIOD_S: f64 = 1e-3;

/// One case's `cost` line: `cost LABEL build-instructions N instructions-per-step M`.
#[derive(Debug, PartialEq)]
pub struct Cost {
    pub label: String,
    pub build: u64,
    pub step: u64,
}

impl Cost {
    pub fn parse(line: &str) -> Cost {
        let words: Vec<&str> = line.split(' ').collect();
        match words[..] {
            ["cost", label, "build-instructions", build, "instructions-per-step", step] => Cost {
                label: label.to_string(),
                build: build.parse().unwrap_or_else(|e| panic!("{line}: {e}")),
                step: step.parse().unwrap_or_else(|e| panic!("{line}: {e}")),
            },
            _ => panic!("not a cost line: {line}"),
        }
    }
}

/// What one run of the firmware printed that the docs quote.
pub struct Run {
    /// The calibration's emulated instructions per SysTick tick.
    pub per_tick: f64,
    /// The step lines of each case (the same for every case).
    pub steps: usize,
    /// The step lines of all cases.
    pub lines: usize,
    pub costs: Vec<Cost>,
}

impl Run {
    fn cost(&self, label: &str) -> &Cost {
        self.costs
            .iter()
            .find(|c| c.label == label)
            .unwrap_or_else(|| panic!("the firmware printed no cost for {label}"))
    }
}

/// The calibration's value in the firmware's first line,
/// `board mps2-an386 cortex-m4f instructions-per-tick 40.000`.
pub fn per_tick(line: &str) -> f64 {
    let value = line
        .strip_prefix("board mps2-an386 cortex-m4f instructions-per-tick ")
        .unwrap_or_else(|| panic!("not the calibration line: {line}"));
    value.parse().unwrap_or_else(|e| panic!("{line}: {e}"))
}

/// A count rounded to the nearest multiple of `unit`, as the prose writes it ("about 2 800").
pub fn to_unit(n: u64, unit: u64) -> String {
    grouped((n + unit / 2) / unit * unit)
}

/// `instructions` at [`CLOCK_HZ`], in seconds.
fn seconds(instructions: u64) -> f64 {
    instructions as f64 / CLOCK_HZ
}

/// A step's time as a percentage of the 1 kHz period, at one decimal ("1.7").
fn percent(instructions: u64) -> String {
    format!("{:.1}", 100.0 * seconds(instructions) / PERIOD_S)
}

/// The table's row for the firmware's case `label`, in docs/firmware.md's words; `grid` and
/// `points` are the tabulated files' `fuzzy.table_grid` and `feedforward.table_points`.
fn row_name(label: &str, grid: usize, points: usize) -> String {
    match label {
        "paper_pid.toml" | "adrc.toml" | "none.toml" => format!("`{label}`"),
        "paper_fuzzy_pid.toml" => "`paper_fuzzy_pid.toml` (exact engine, built-in rules)".into(),
        "paper_fuzzy_pid.toml+fis" => "`paper_fuzzy_pid.toml` with `paper_fuzzy_pid.fis`".into(),
        "feedforward_fuzzy_pid.toml" => {
            "`feedforward_fuzzy_pid.toml` with `robots/paper.toml`".into()
        }
        "paper_fuzzy_pid_table.toml" => {
            format!("`paper_fuzzy_pid_table.toml` (the schedule on {grid} × {grid} nodes)")
        }
        "feedforward_fuzzy_pid_table.toml" => format!(
            "`feedforward_fuzzy_pid_table.toml` ({grid} × {grid}, inverse statics on {points} pitches)"
        ),
        _ => panic!("docs/firmware.md's table has no row for the firmware's case {label}"),
    }
}

/// A shipped controller file as the simulator reads it.
fn controller_file(file: &str) -> antisway_control::ControllerConfig {
    let path = workspace_root().join("controllers").join(file);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    antisway_experiments::controllers::parse_controller(file, &text)
        .unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Checks docs/firmware.md's table and prose and README.md's bullet against `run`; returns
/// how many quotes were checked.
pub fn check(run: &Run) -> usize {
    let table = controller_file("paper_fuzzy_pid_table.toml");
    let ff_table = controller_file("feedforward_fuzzy_pid_table.toml");
    let grid = table
        .fuzzy
        .table_grid
        .expect("the tabulated fuzzy PID has a grid");
    assert_eq!(ff_table.fuzzy.table_grid, Some(grid), "one grid for both");
    let points = ff_table
        .feedforward
        .table_points
        .expect("the tabulated feedforward has its statics' points");

    let pid = run.cost("paper_pid.toml");
    let fuzzy = run.cost("paper_fuzzy_pid.toml");
    let feedforward = run.cost("feedforward_fuzzy_pid.toml");
    let tabulated = run.cost("paper_fuzzy_pid_table.toml");
    let ff_tabulated = run.cost("feedforward_fuzzy_pid_table.toml");

    let mut doc = Doc::open("docs/firmware.md");
    // The section's opening and the calibration.
    doc.says(&format!(
        "through the {} measurements of `tests/c/closed_loop.c`",
        grouped(run.steps as u64)
    ));
    doc.says(&format!(
        "so SysTick ({:.0} MHz) counts one tick per {:.0} instructions",
        1e3 / run.per_tick,
        run.per_tick
    ));
    doc.says(&format!("(it printed {:.3})", run.per_tick));
    doc.says(&format!(
        "the emulated instructions of its {} steps",
        grouped(run.steps as u64)
    ));
    // The table, row by row.
    for c in &run.costs {
        doc.says(&format!(
            "| {} | {} | {} |",
            row_name(&c.label, grid, points),
            grouped(c.step),
            grouped(c.build)
        ));
    }
    // The build section's summary of it.
    doc.says(&format!(
        "a PID step takes about {} instructions and an exact fuzzy PID step about {} —",
        to_unit(pid.step, 100),
        to_unit(fuzzy.step, 1000)
    ));
    doc.says(&format!(
        "on its tabulated schedule (`fuzzy.table_grid`) {} —",
        to_unit(tabulated.step, 100)
    ));
    // The times at 168 MHz after the table.
    doc.says(&format!(
        "at 168 MHz the PID's step is about {:.0} µs ({} % of a 1 kHz period), \
         the exact fuzzy PID's at least {:.1} ms and the feedforward's at least {:.1} ms",
        seconds(pid.step) * 1e6,
        percent(pid.step),
        seconds(fuzzy.step) * 1e3,
        seconds(feedforward.step) * 1e3
    ));
    doc.says(&format!(
        "Tabulated, both fit: {:.0} µs ({} % of the period) for the paper's fuzzy PID on its \
         {grid} × {grid} schedule",
        seconds(tabulated.step) * 1e6,
        percent(tabulated.step)
    ));
    doc.says(&format!(
        "{:.1} s at start-up for its {} exact evaluations) and {:.0} µs ({} %) for the \
         feedforward fuzzy PID with its inverse statics on {points} rear-arm pitches",
        seconds(tabulated.build),
        grouped((grid * grid) as u64),
        seconds(ff_tabulated.step) * 1e6,
        percent(ff_tabulated.step)
    ));
    doc.says(&format!(
        "6 KB more, {:.1} s at start-up",
        seconds(ff_tabulated.build)
    ));
    // "What the tests check".
    doc.says(&format!(
        "the firmware's {} lines on the emulated Cortex-M4F equal the host's",
        grouped(run.lines as u64)
    ));
    let mut checked = doc.checked();
    doc.finish();

    let mut readme = Doc::open("README.md");
    readme.says(&format!(
        "A step there costs {} instructions for the PID but {} for the paper's exact fuzzy PID \
         (f64 and `exp` in software: at least {:.1} ms at 168 MHz, too slow for 1 kHz); on its \
         tabulated schedule (`fuzzy.table_grid = {grid}`) {},",
        to_unit(pid.step, 100),
        to_unit(fuzzy.step, 1000),
        seconds(fuzzy.step) * 1e3,
        to_unit(tabulated.step, 100)
    ));
    checked += readme.checked();
    readme.finish();
    checked
}

#[test]
fn the_firmwares_lines_are_read_and_rounded_as_the_docs_print_them() {
    assert_eq!(
        Cost::parse("cost paper_pid.toml build-instructions 126960 instructions-per-step 2825"),
        Cost {
            label: "paper_pid.toml".into(),
            build: 126_960,
            step: 2825
        }
    );
    assert!(std::panic::catch_unwind(|| Cost::parse("cost paper_pid.toml 126960")).is_err());
    assert_eq!(
        per_tick("board mps2-an386 cortex-m4f instructions-per-tick 40.000"),
        40.0
    );
    assert_eq!(to_unit(2825, 100), "2 800");
    assert_eq!(to_unit(2850, 100), "2 900");
    assert_eq!(to_unit(133_507, 1000), "134 000");
    assert_eq!(to_unit(8027, 100), "8 000");
    assert_eq!(percent(2825), "1.7");
    assert_eq!(format!("{:.1}", seconds(133_507) * 1e3), "0.8");
}

//! Field chaos: every numeric field of the built-in scenarios set to every nasty value.
//!
//! For each scenario in [`SCENARIOS`], every numeric leaf of its TOML text (integers and
//! floats, in every table but `[calibration]`, the record no run reads — `[controller]`
//! included, though the built-in scenarios hold none there) is replaced, one at a time, by
//! each value of [`NASTY_FLOATS`] and the original × 1e6 and × 1e-6 (integer fields: each of
//! [`INTEGERS`]); the `[robot]` overrides a scenario leaves out are probed the same way,
//! from the paper robot's value (they reach the robot model's own checks). The edited
//! document is written back with the `toml` crate and read as a user's file is:
//! `Scenario::from_toml_str`, `build()` (`build_crossing()` for a scenario with a
//! `[plan.forearm_crossing]`), then the uncontrolled run and one with the paper's PID
//! (`try_run` / `run_crossing`, the fallible runners).
//!
//! A case passes when it is refused with an error whose text names the field (its whole
//! dotted path or its last component), with readable numbers (no run of more than
//! [`antisway_testkit::MAX_DIGITS`] digits: 1e300 written out) and no NaN the file does not hold; or when both
//! runs finish with finite δ figures (peak, min, max, std; for a crossing, of the whole
//! crossing and of each phase). It fails on a panic (caught, with its message and place), a
//! run that diverges or ends with a non-finite figure, an error that does not name the field,
//! a controller that refuses a model the simulator built, and on two absurd values accepted
//! without a word: a magnitude of [`ABSURD`] (1e300) or more that runs (every field has a
//! ceiling far below), and a 5e-324 or 1e-300 that runs where the field refuses 0 (a
//! missing floor: the value is 0 in all but name). Every failure is listed (scenario, field,
//! value, what happened) before the test fails; `FIELD_CHAOS_LIST=1` (with `--nocapture`)
//! prints every case's outcome and message.
//!
//! One run-time refusal is not a failure but listed: `run_crossing` refusing the forearm's
//! plan from the pose phase 1 ended in (`plan.forearm_crossing.forearm_pitch_peak`: the
//! controller left θ1 where the plan's lean leaves the joint's range — valid input whose
//! outcome no single field decides; the PID with a 2e5 kg·m² box inertia pins θ1 at its
//! 60° stop).
//!
//! Hangs: a model of more plant steps than [`MAX_TEST_STEPS`] is not run (listed as
//! skipped; a failure only if it exceeds the simulator's own `MAX_PLANT_STEPS`, which
//! validation should have refused), and each case runs on a worker thread watched by the
//! test's thread: a case still running after [`CASE_TIMEOUT`] is reported as a hang.
//!
//! Deterministic: the cases and their values are fixed, each run is seeded by its scenario,
//! and the report is in case order whatever the workers' timing. Both runs (no control and
//! the PID) are made for every case of every scenario: ≈ 4150 cases, 10–20 s on two cores
//! in the test profile.

mod common;

use std::fmt::Write as _;
use std::sync::Arc;
use std::time::{Duration, Instant};

use antisway_control::config::ControllerKind;
use antisway_control::Controller;
use antisway_model::Robot;
use antisway_sim::crossing::PhaseSummary;
use antisway_sim::{builtin, run_crossing, try_run, Model, Scenario, SimError, Summary};
use antisway_testkit::{
    edits, leaf_at, missing_floors, numeric_leaves, refusal_fault, run_cases, scaled, Findings,
    Leaf, LeafPath, Number, NASTY_FLOATS,
};

/// The scenarios probed (names of `builtin::SCENARIOS`).
const SCENARIOS: [&str; 6] = [
    "paper-calm",
    "paper-tail",
    "paper-head",
    "paper-prototype-calm",
    "paper-prototype-fans",
    "full-crossing",
];

/// The nasty values of an integer field.
const INTEGERS: [i64; 5] = [0, -1, 1 << 62, i64::MAX, i64::MIN];

/// Plant steps (periods × substeps, both phases) beyond which a case is not run here: 50
/// paper crossings at 1 kHz.
const MAX_TEST_STEPS: f64 = 2_052_500.0;

/// The simulator's own ceiling (`antisway_sim::scenario::MAX_PLANT_STEPS`).
const SIM_MAX_STEPS: f64 = antisway_sim::scenario::MAX_PLANT_STEPS;

/// A case still running after this long is a hang.
const CASE_TIMEOUT: Duration = Duration::from_secs(20);

/// One case: a scenario's text with one field set to one value.
struct Case {
    scenario: &'static str,
    /// Dotted path of the field as written in the file (`wind.force`, `plan.forearm_crossing.duration`).
    key: String,
    value: Number,
    /// The edited document.
    text: String,
}

impl Case {
    fn label(&self) -> String {
        format!("{} {} = {}", self.scenario, self.key, self.value)
    }
}

/// The `[robot]` overrides a scenario may give, with the paper robot's value.
fn robot_overrides() -> Vec<(&'static str, f64)> {
    let r = Robot::paper();
    vec![
        ("box_arm_length", r.box_arm_length),
        ("rear_arm_centroid", r.rear_arm_centroid),
        ("rear_wheel_distance", r.rear_wheel_distance),
        ("forearm_length", r.forearm_length),
        ("forearm_centroid_from_line", r.forearm_centroid_from_line),
        ("line_radius", r.line_radius),
        ("box_mass", r.box_mass),
        ("forearm_mass", r.forearm_mass),
        ("rear_arm_mass", r.rear_arm_mass),
        ("forearm_wheel_mass", r.forearm_wheel_mass),
        ("rear_wheel_mass", r.rear_wheel_mass),
        ("box_inertia", r.box_inertia),
        ("forearm_inertia", r.forearm_inertia),
        ("rear_arm_inertia", r.rear_arm_inertia),
        ("gravity", r.gravity),
    ]
}

/// A scenario's nasty values for a field holding `original`: for a float field
/// [`NASTY_FLOATS`] and its own value [`scaled`], for an integer field [`INTEGERS`].
fn nasty_values(original: Number) -> Vec<Number> {
    match original {
        Number::Float(v) => NASTY_FLOATS
            .into_iter()
            .chain(scaled(v))
            .map(Number::Float)
            .collect(),
        Number::Int(_) => INTEGERS.map(Number::Int).to_vec(),
    }
}

fn cases() -> Vec<Case> {
    let mut out = vec![];
    for scenario in SCENARIOS {
        let text = builtin::scenario_text(scenario).expect("a built-in scenario");
        let doc: toml::Value = toml::from_str(text).expect("the built-in scenario parses");
        // `[calibration]` is a record no run reads.
        let mut leaves: Vec<Leaf> = numeric_leaves(&doc)
            .into_iter()
            .filter(|l| l.path.first_key() != Some("calibration"))
            .collect();
        // The robot overrides the file leaves out (the paper robot's values).
        for (name, v) in robot_overrides() {
            let path = LeafPath::of_keys(&["robot", name]);
            if leaf_at(&doc, &path).is_none() {
                leaves.push(Leaf {
                    path,
                    value: Number::Float(v),
                });
            }
        }
        assert!(
            leaves.len() > 30,
            "{scenario}: only {} numeric fields",
            leaves.len()
        );
        for e in edits(scenario, &doc, &leaves, nasty_values) {
            out.push(Case {
                scenario,
                key: e.path.to_string(),
                value: e.value,
                text: e.text,
            });
        }
    }
    out
}

/// What became of a case.
#[derive(Debug)]
enum Outcome {
    /// Refused, the error (its message kept) naming the field.
    Refused(String),
    /// Both runs finished with finite figures.
    Ran,
    /// Not run: too many plant steps for this test (within the simulator's own bound).
    Skipped(String),
    /// `run_crossing` refused the forearm's plan from the pose phase 1 ended in (the
    /// controller left θ1 where the plan's lean leaves the joint's range): valid input, a
    /// run-time refusal with a clear error, but naming the peak, not the field edited.
    RefusedAtSwitch(String),
    Failed(String),
}

fn refused(key: &str, value: Number, stage: &str, message: String) -> Outcome {
    let last = key.rsplit('.').next().unwrap_or(key);
    match refusal_fault(&message, [key, last], value) {
        Some(why) => Outcome::Failed(format!("{stage} refused it {why}: {message}")),
        None => Outcome::Refused(message),
    }
}

/// The paper's PID (or no control) for `model`; a refusal is a finding.
fn controller(kind: ControllerKind, model: &Model) -> Result<Box<dyn Controller + Send>, String> {
    common::controller(kind, model)
        .map_err(|e| format!("{kind:?} controller refused the model the simulator built: {e}"))
}

/// Which of a summary's δ figures is not finite.
fn non_finite(figures: &[(&str, f64)]) -> Option<String> {
    let bad: Vec<String> = figures
        .iter()
        .filter(|(_, v)| !v.is_finite())
        .map(|(n, v)| format!("{n} = {v}"))
        .collect();
    (!bad.is_empty()).then(|| bad.join(", "))
}

fn summary_figures(s: &Summary) -> Option<String> {
    non_finite(&[
        ("peak_offset_mm", s.peak_offset_mm),
        ("min_offset_mm", s.min_offset_mm),
        ("max_offset_mm", s.max_offset_mm),
        ("std_offset_mm", s.std_offset_mm),
    ])
}

fn phase_figures(s: &PhaseSummary) -> Option<String> {
    non_finite(&[
        ("peak_offset_mm", s.peak_offset_mm),
        ("min_offset_mm", s.min_offset_mm),
        ("max_offset_mm", s.max_offset_mm),
        ("std_offset_mm", s.std_offset_mm),
    ])
}

fn steps(m: &Model) -> f64 {
    m.periods as f64 * m.substeps as f64
}

fn too_many(steps: f64) -> Option<Outcome> {
    if steps > SIM_MAX_STEPS {
        Some(Outcome::Failed(format!(
            "accepted a model of {steps:.3e} plant steps, beyond the simulator's own MAX_PLANT_STEPS = {SIM_MAX_STEPS:.0e} (not run)"
        )))
    } else if steps > MAX_TEST_STEPS {
        Some(Outcome::Skipped(format!("{steps:.3e} plant steps")))
    } else {
        None
    }
}

const KINDS: [ControllerKind; 2] = [ControllerKind::None, ControllerKind::Pid];

fn run_case(case: &Case) -> Outcome {
    let key = case.key.as_str();
    let s = match Scenario::from_toml_str(&case.text) {
        Ok(s) => s,
        Err(e) => return refused(key, case.value, "from_toml_str", e.to_string()),
    };
    if s.plan.forearm_crossing.is_some() {
        let c = match s.build_crossing() {
            Ok(c) => c,
            Err(e) => return refused(key, case.value, "build_crossing", e.to_string()),
        };
        if let Some(o) = too_many(steps(&c.rear_phase) + steps(&c.forearm_template)) {
            return o;
        }
        for kind in KINDS {
            let mut ctl = match controller(kind, &c.rear_phase) {
                Ok(c) => c,
                Err(e) => return Outcome::Failed(e),
            };
            let r = match run_crossing(&c, &mut ctl, false) {
                Ok(r) => r,
                // The pose phase 1 reached puts the forearm's plan out of its range: a
                // run-time outcome no field decides alone (listed, not failed).
                Err(SimError::Invalid { field, message })
                    if field == "plan.forearm_crossing.forearm_pitch_peak" =>
                {
                    return Outcome::RefusedAtSwitch(format!("({kind:?}) `{field}`: {message}"));
                }
                Err(e) => {
                    return refused(
                        key,
                        case.value,
                        &format!("run_crossing ({kind:?})"),
                        e.to_string(),
                    )
                }
            };
            let sm = &r.summary;
            for (part, p) in [
                ("whole", &sm.whole),
                ("rear phase", &sm.rear_phase),
                ("forearm phase", &sm.forearm_phase),
            ] {
                if let Some(bad) = phase_figures(p) {
                    return Outcome::Failed(format!(
                        "run_crossing ({kind:?}) finished without an error but the {part}'s figures are not finite: {bad}"
                    ));
                }
            }
        }
    } else {
        let m = match s.build() {
            Ok(m) => m,
            Err(e) => return refused(key, case.value, "build", e.to_string()),
        };
        if let Some(o) = too_many(steps(&m)) {
            return o;
        }
        for kind in KINDS {
            let mut ctl = match controller(kind, &m) {
                Ok(c) => c,
                Err(e) => return Outcome::Failed(e),
            };
            let r = match try_run(&m, &mut ctl, false) {
                Ok(r) => r,
                Err(e) => {
                    return refused(
                        key,
                        case.value,
                        &format!("try_run ({kind:?})"),
                        e.to_string(),
                    )
                }
            };
            if let Some(bad) = summary_figures(&r.summary) {
                return Outcome::Failed(format!(
                    "try_run ({kind:?}) finished without an error but its figures are not finite: {bad}"
                ));
            }
        }
    }
    // Every physical field has a plausibility ceiling far below this: a run of one so
    // large is an absurd value accepted without a word.
    if let Number::Float(v) = case.value {
        if v.abs() >= ABSURD {
            return Outcome::Failed(format!(
                "accepted and ran: {} is no plausible value of any field (no ceiling?)",
                case.value
            ));
        }
    }
    Outcome::Ran
}

/// A magnitude no field may take (every ceiling is far below it).
const ABSURD: f64 = 1e300;

#[test]
fn every_numeric_field_set_to_every_nasty_value_is_refused_by_name_or_runs_finite() {
    let started = Instant::now();
    let cases = Arc::new(cases());
    let n = cases.len();
    let run = run_cases(cases.clone(), CASE_TIMEOUT, run_case);
    let workers = run.workers;
    // A panic, a hang or a case never run is a failure.
    let (mut outcomes, slowest) = run.outcomes(Outcome::Failed);
    let slowest = slowest.unwrap_or((Duration::ZERO, 0));

    // A field that refuses 0 must refuse what is 0 in all but name: a subnormal or 1e-300
    // that runs there is a missing floor (it acts as the refused 0, or overflows a quotient).
    let keyed: Vec<((&str, &str), Number)> = cases
        .iter()
        .map(|c| ((c.scenario, c.key.as_str()), c.value))
        .collect();
    let floors = missing_floors(
        &keyed,
        |i| matches!(outcomes[i], Outcome::Refused(_)),
        |i| matches!(outcomes[i], Outcome::Ran),
    );
    for i in floors {
        outcomes[i] = Outcome::Failed(format!(
            "accepted and ran, though {} = 0 is refused: a value this small is 0 in all but name (no floor?)",
            cases[i].key
        ));
    }
    let mut findings = Findings::new();
    let mut skipped = String::new();
    let mut at_switch = String::new();
    let (mut refused, mut ran) = (0, 0);
    // FIELD_CHAOS_LIST=1 prints every case's outcome.
    let list = std::env::var_os("FIELD_CHAOS_LIST").is_some();
    for (case, what) in cases.iter().zip(&outcomes) {
        if list {
            let shown = match what {
                Outcome::Refused(message) => format!("refused: {message}"),
                Outcome::Ran => "ran finite".into(),
                other => format!("{other:?}"),
            };
            eprintln!("{}: {shown}", case.label());
        }
        match what {
            Outcome::Refused(_) => refused += 1,
            Outcome::Ran => ran += 1,
            Outcome::Skipped(why) => {
                let _ = writeln!(skipped, "  {}: {why}", case.label());
            }
            Outcome::RefusedAtSwitch(why) => {
                let _ = writeln!(at_switch, "  {}: {why}", case.label());
            }
            Outcome::Failed(why) => findings.note(case.label(), why),
        }
    }
    eprintln!(
        "field chaos: {n} cases ({} scenarios) in {:.1} s on {workers} threads: {refused} refused by name, {ran} ran finite, {} failed; slowest {:.2} s ({})",
        SCENARIOS.len(),
        started.elapsed().as_secs_f64(),
        findings.len(),
        slowest.0.as_secs_f64(),
        cases[slowest.1].label()
    );
    if !at_switch.is_empty() {
        eprintln!("refused at the switch (the pose phase 1 reached):\n{at_switch}");
    }
    if !skipped.is_empty() {
        eprintln!("skipped (too many plant steps for this test, within the simulator's bound):\n{skipped}");
    }
    findings.assert_none();
}

//! The simulator adapter: parameter mapping onto scenario fields and the metrics loop.

use antisway_control::Controller;
use antisway_control::ControllerKind;
use antisway_model::Robot;
use antisway_sim::scenario::WindSide;
mod common;
use antisway_sim::{builtin, Scenario};
use antisway_sweep::sim_eval::{crossing_metrics, SimController, SimEvaluator};
use antisway_sweep::{Evaluate, Metrics, Sample, SweepSpec, Value};
use common::short_base;

fn evaluator() -> SimEvaluator {
    SimEvaluator::new(short_base(), Robot::paper(), None).unwrap()
}

fn sample(values: &[(&str, Value)]) -> Sample {
    let mut v: Vec<(String, Value)> = values
        .iter()
        .map(|(n, x)| (n.to_string(), x.clone()))
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    Sample {
        index: 0,
        simulation_seed: 77,
        values: v,
    }
}

#[test]
fn friendly_names_and_dotted_paths_reach_the_scenario() {
    let e = evaluator();
    let s = e
        .scenario(&sample(&[
            ("static_friction_torque", Value::Number(0.5)),
            ("wind_speed", Value::Number(8.0)),
            ("wind_side", Value::Text("head".into())),
            ("payload_mass", Value::Number(1.5)),
            ("sensor_noise", Value::Number(1e-4)),
            ("swing.damping", Value::Number(12.0)),
            ("gust_intensity", Value::Number(3.0)),
        ]))
        .unwrap();
    assert_eq!(s.friction.static_torque, 0.5);
    // The base has kinetic = static; the ratio is kept so kinetic never exceeds static.
    let b = short_base();
    assert_eq!(
        s.friction.kinetic_torque,
        0.5 * b.friction.kinetic_torque / b.friction.static_torque
    );
    assert_eq!(s.wind.speed, Some(8.0));
    assert_eq!(
        s.wind.force, None,
        "a sampled speed replaces the base force"
    );
    assert_eq!(s.wind.side, WindSide::Head);
    assert_eq!(s.robot.payload_mass, 1.5);
    assert_eq!(s.sensor.noise_std, 1e-4);
    assert_eq!(s.swing.damping, 12.0);
    assert_eq!(s.wind.gust_amplitude, 3.0);
    assert_eq!(
        s.seed, 77,
        "the sample's simulation seed seeds the scenario"
    );
}

#[test]
fn unusable_values_are_reported_with_the_field() {
    let e = evaluator();
    let err = e
        .prepare(&sample(&[("wind_side", Value::Text("sideways".into()))]))
        .err()
        .unwrap();
    assert!(err.contains("sideways") || err.contains("side"), "{err}");
    let err = e
        .prepare(&sample(&[("payload_mass", Value::Number(-1.0))]))
        .err()
        .unwrap();
    assert!(err.contains("payload_mass"), "{err}");
    let err = e
        .scenario(&sample(&[("integration.substeps", Value::Number(1.5))]))
        .err()
        .unwrap();
    assert!(
        err.contains("integration.substeps") && err.contains("whole number"),
        "{err}"
    );
}

#[test]
fn spec_checks_catch_a_wind_that_cannot_blow() {
    let e = evaluator();
    let known = e.parameters();
    assert!(known.iter().any(|k| k == "wind.turbulence_intensity"));
    assert!(
        !known.iter().any(|k| k == "seed"),
        "the seed is the sweep's"
    );
    let text = "scenario = \"paper-calm\"\ncontrollers = [\"none\"]\nsamples = 2\nseed = 1\n[parameters]\nwind_speed = { dist = \"uniform\", low = 1.0, high = 5.0 }\n";
    let spec = SweepSpec::from_toml(text, &known).unwrap();
    let err = e.check_spec(&spec).unwrap_err();
    assert!(err.contains("wind_side"), "{err}");
    let choice =
        format!("{text}wind_side = {{ dist = \"choice\", values = [\"tail\", \"sideways\"] }}\n");
    let spec = SweepSpec::from_toml(&choice, &known).unwrap();
    let err = e.check_spec(&spec).unwrap_err();
    assert!(
        err.contains("parameters.wind_side") && err.contains("sideways"),
        "{err}"
    );
    let spec = SweepSpec::from_toml(&text.replace("wind_speed", "\"wind.nonsense\""), &known);
    assert!(spec.unwrap_err().to_string().contains("unknown parameter"));
    // Unquoted, a dotted key is a TOML sub-table: the error says to quote it.
    let e = SweepSpec::from_toml(&text.replace("wind_speed", "wind.edge"), &known)
        .unwrap_err()
        .to_string();
    assert!(e.contains("\"wind.edge\"") && e.contains("quote"), "{e}");
    let spec = SweepSpec::from_toml(&text.replace("wind_speed", "\"wind.edge\""), &known).unwrap();
    assert!(spec.parameters.contains_key("wind.edge"));
}

/// The sweep's metrics loop before it became a call of `antisway_sim::run` (measure, control,
/// observe, step at every control instant, with its own statistics): kept here as the
/// reference the summary-based metrics must reproduce.
fn reference_metrics(model: &antisway_sim::Model, controller: &mut dyn Controller) -> Metrics {
    let mut d = model.make_data();
    controller.reset();
    let mut cmd_speed = 0.0;
    let (mut n, mut mean, mut m2) = (0u64, 0.0f64, 0.0f64);
    let (mut peak, mut peak_swing, mut peak_speed) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..=model.periods {
        let m = model.measure(&mut d);
        if k < model.periods {
            cmd_speed = controller.step(&m).forearm_speed;
        }
        let o = model.observe(&d);
        n += 1;
        let delta = o.body_offset - mean;
        mean += delta / n as f64;
        m2 += delta * (o.body_offset - mean);
        peak = peak.max(o.body_offset.abs());
        peak_swing = peak_swing.max(o.swing_angle.abs());
        peak_speed = peak_speed.max(o.forearm_rate.abs());
        if k < model.periods {
            model.step(&mut d, cmd_speed);
        }
    }
    Metrics {
        peak_offset: peak,
        std_offset: (m2 / n as f64).sqrt(),
        max_swing_angle: peak_swing,
        slip_events: d.counters.breakaways as u64,
        peak_joint_speed: peak_speed,
        unresolved_events: d.counters.unresolved_events as u64,
        phase_peaks: None,
    }
}

/// Relative difference of two metrics values.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn the_metrics_are_the_simulators_run_summary() {
    let e = evaluator();
    let prepared = e
        .prepare(&sample(&[
            ("wind_side", Value::Text("tail".into())),
            ("sensor_noise", Value::Number(2e-4)),
        ]))
        .unwrap();
    for kind in [
        ControllerKind::None,
        ControllerKind::Pid,
        ControllerKind::FuzzyPid,
        ControllerKind::FeedforwardFuzzyPid,
    ] {
        let mut c = SimController::of_kind(kind);
        c.compile_surface(101).unwrap();
        let m = crossing_metrics(
            &prepared.model,
            e.controller(&prepared, &c).unwrap().as_mut(),
        );
        let r = reference_metrics(
            &prepared.model,
            e.controller(&prepared, &c).unwrap().as_mut(),
        );
        eprintln!("{kind:?}: {m:?}\n   vs {r:?}");
        // Equal but for the mm ↔ m conversion of the summary (a few ulps).
        assert!(
            rel(m.peak_offset, r.peak_offset) < 1e-15,
            "{kind:?}: {m:?} vs {r:?}"
        );
        assert!(
            rel(m.std_offset, r.std_offset) < 1e-12,
            "{kind:?}: {m:?} vs {r:?}"
        );
        assert_eq!(m.max_swing_angle, r.max_swing_angle, "{kind:?}");
        assert_eq!(m.peak_joint_speed, r.peak_joint_speed, "{kind:?}");
        assert_eq!(m.slip_events, r.slip_events, "{kind:?}");
        assert_eq!(m.unresolved_events, r.unresolved_events, "{kind:?}");
        assert!(m.peak_offset > 0.0 && m.max_swing_angle > 0.0);
        if kind == ControllerKind::None {
            assert_eq!(m.peak_joint_speed, 0.0, "`none` holds the forearm");
        } else {
            assert!(m.peak_joint_speed > 0.0);
        }
        // Same sample, same bits.
        let again = crossing_metrics(
            &prepared.model,
            e.controller(&prepared, &c).unwrap().as_mut(),
        );
        assert_eq!(m, again);
    }
}

#[test]
fn a_compiled_fuzzy_surface_stays_close_to_the_exact_engine() {
    let e = evaluator();
    let exact = SimController::of_kind(ControllerKind::FuzzyPid);
    let mut tabulated = exact.clone();
    let err = tabulated
        .compile_surface(101)
        .unwrap()
        .expect("fuzzy-pid has a schedule");
    assert_eq!(err.len(), 3);
    assert!(err.iter().all(|x| *x > 0.0 && *x < 0.05), "{err:?}");
    let prepared = e
        .prepare(&sample(&[("wind_side", Value::Text("tail".into()))]))
        .unwrap();
    let a = e.evaluate(&prepared, &exact).unwrap();
    let b = e.evaluate(&prepared, &tabulated).unwrap();
    assert_ne!(a, b, "the tabulated schedule really is used");
    assert!(
        (a.peak_offset - b.peak_offset).abs() < 1e-5 + 0.02 * a.peak_offset,
        "{a:?} vs {b:?}"
    );
    // Controllers without a schedule are left alone.
    let mut pid = SimController::of_kind(ControllerKind::Pid);
    assert_eq!(pid.compile_surface(101).unwrap(), None);
    assert!(pid.table.is_none());
}

/// The schedule table built and checked in parallel is the sequential one, bit for bit.
#[test]
fn the_parallel_gain_table_is_the_sequential_one() {
    use antisway_control::{EngineSchedule, GainTable};
    use antisway_sweep::sim_eval::{parallel_gain_table, parallel_max_error};
    let mut exact = EngineSchedule::builtin("paper").unwrap();
    let seq = GainTable::tabulate(&mut exact, (-30.0, 30.0), (-15.0, 15.0), 41, 41).unwrap();
    let par = parallel_gain_table(&exact, [-30.0, 30.0], [-15.0, 15.0], 41).unwrap();
    assert_eq!(seq, par);
    assert_eq!(seq.max_error(&mut exact), parallel_max_error(&par, &exact));
    assert!(parallel_gain_table(&exact, [1.0, 1.0], [-15.0, 15.0], 41).is_err());
}

#[test]
fn a_whole_crossing_base_sweeps_both_arms_crossings() {
    // The short calm base with the forearm's crossing after the rear arm's, each 8 s.
    let mut whole = short_base();
    whole.plan.forearm_crossing = Some(antisway_sim::scenario::ForearmCrossingSection {
        rise_start: Some(0.5),
        rise_end: Some(4.0),
        return_end: Some(7.0),
        duration: Some(8.0),
        ..Default::default()
    });
    let e = SimEvaluator::new(whole, Robot::paper(), None).unwrap();
    let one = evaluator();
    let s = sample(&[("static_friction_torque", Value::Number(0.8))]);
    let (pw, p1) = (e.prepare(&s).unwrap(), one.prepare(&s).unwrap());
    assert!(pw.crossing.is_some() && p1.crossing.is_none());
    for kind in [ControllerKind::None, ControllerKind::Pid] {
        let c = SimController::of_kind(kind);
        let mw = e.evaluate(&pw, &c).unwrap();
        let m1 = one.evaluate(&p1, &c).unwrap();
        // The metrics are run_crossing's over both phases ...
        let r = antisway_sim::run_crossing(
            pw.crossing.as_ref().unwrap(),
            e.controller(&pw, &c).unwrap().as_mut(),
            false,
        )
        .unwrap()
        .summary;
        assert_eq!(mw.peak_offset, r.whole.peak_offset_mm * 1e-3, "{kind:?}");
        assert_eq!(mw.slip_events, r.whole.counters.breakaways as u64);
        assert_eq!(
            mw.unresolved_events,
            r.whole.counters.unresolved_events as u64
        );
        // ... whose first phase is the rear-arm-only run of the same sample.
        assert!(
            (r.rear_phase.peak_offset_mm * 1e-3 - m1.peak_offset).abs() < 1e-12,
            "{kind:?}: {} vs {}",
            r.rear_phase.peak_offset_mm,
            m1.peak_offset * 1e3
        );
        assert!(mw.peak_offset >= m1.peak_offset - 1e-12);
        assert!(
            r.forearm_phase.peak_offset_mm > 0.0,
            "{kind:?}: phase 2 swings"
        );
        // Each phase's own peak (samples.csv's phase columns), the larger of them the whole's.
        let [rear, forearm] = mw.phase_peaks.expect("a whole crossing has phase peaks");
        assert_eq!(rear, r.rear_phase.peak_offset_mm * 1e-3, "{kind:?}");
        assert_eq!(forearm, r.forearm_phase.peak_offset_mm * 1e-3, "{kind:?}");
        assert_eq!(rear.max(forearm), mw.peak_offset, "{kind:?}");
        assert!(m1.phase_peaks.is_none());
    }
}

/// Sample 1247 of `sweeps/perf.toml` under the paper's PID: a slip began at ψ̇ = 0 to rounding
/// (+3e-20 rad/s) with the needed torque 3e-4 N·m above the limit; the sign of that rounding
/// sent the search to the wrong branch, which found the slip over at once and met the same
/// event until the simulator's event budget ran out (one unresolved step; 7 runs of that
/// sweep's 40 000 had one). Now a rate below `SLIP_RATE_EPS` counts as zero there.
#[test]
fn a_slip_from_rest_to_rounding_is_located() {
    let base = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
    let e = SimEvaluator::new(base, Robot::paper(), None).unwrap();
    let n = |x: f64| Value::Number(x);
    let mut s = sample(&[
        ("friction_variation", n(0.09081701488955249)),
        ("payload_mass", n(0.316706085923488)),
        ("sensor_bias", n(0.0004720976749424272)),
        ("sensor_noise", n(0.00018412765340904946)),
        ("static_friction_torque", n(0.8189822019373805)),
        ("turbulence_intensity", n(0.1320196122576466)),
        ("wind_duration", n(5.478722380889131)),
        ("wind_side", Value::Text("head".into())),
        ("wind_speed", n(10.154430781801782)),
        ("wind_start", n(15.599113559223365)),
    ]);
    s.index = 1247;
    s.simulation_seed = 12862524157356892958;
    let prepared = e.prepare(&s).unwrap();
    let c = SimController::of_kind(ControllerKind::Pid);
    let m = crossing_metrics(
        &prepared.model,
        e.controller(&prepared, &c).unwrap().as_mut(),
    );
    assert!(m.slip_events > 100, "{m:?}");
    assert_eq!(m.unresolved_events, 0, "{m:?}");
}

//! The must-show physics checks of the simulator.

mod common;

use antisway_control::{Command, Controller, Measurement};
use antisway_model::{Loads, Robot};
use antisway_sim::scenario::WindSide;
use antisway_sim::{run, Contact, Scenario, Trajectory};

/// Holds θ1 (ω = 0).
struct Hold;
impl Controller for Hold {
    fn step(&mut self, _: &Measurement) -> Command {
        Command {
            forearm_speed: 0.0,
            fault: None,
        }
    }
    fn reset(&mut self) {}
}

/// A small proportional–derivative law on δ, enough to close the loop in tests
/// (the real controllers live in antisway-control). ∂δ/∂θ1 < 0, so ω = +k·δ.
struct Pd;
impl Controller for Pd {
    fn step(&mut self, m: &Measurement) -> Command {
        Command {
            forearm_speed: (8.0 * m.body_offset + 0.5 * m.body_offset_rate).clamp(-1.0, 1.0),
            fault: None,
        }
    }
    fn reset(&mut self) {}
}

fn paper_like() -> Scenario {
    let mut s = Scenario::default();
    s.plan.rear_pitch_peak = 11f64.to_radians();
    s.friction.static_torque = 1.0;
    s.friction.kinetic_torque = 1.0;
    s.swing.damping = 17.0;
    s
}

#[test]
fn frictionless_slow_crossing_settles_on_the_static_solution() {
    let mut s = Scenario::default();
    s.friction.static_torque = 0.0;
    s.friction.kinetic_torque = 0.0;
    s.swing.damping = 40.0; // ζ ≈ 0.5
    s.duration = 90.0;
    // θ5 rises very slowly (over 59 s) to 0.2 rad and is then held for 30 s.
    let plan = Trajectory::moves(0.0, &[(1.0, 60.0, 0.2)]).unwrap();
    let m = s.build_with(&Robot::paper(), Some(plan)).unwrap();
    let r = run(&m, &mut Hold, true);
    let last = *r.trace.unwrap().last().unwrap();
    assert!((last.rear_pitch - 0.2).abs() < 1e-12);
    // The robot-model issue's static solution (closed form), and an independent bisection.
    let want = Robot::paper()
        .static_equilibrium(0.0, last.rear_pitch, Loads::NONE)
        .unwrap()
        .body_offset;
    let bisect = common::static_offset(&Robot::paper(), 0.0, last.rear_pitch);
    assert!((want - bisect).abs() < 1e-9, "{want} vs {bisect}");
    assert!(
        (last.body_offset - want).abs() < 1e-6,
        "δ = {} m, static solution {} m",
        last.body_offset,
        want
    );
    assert!(
        want > 0.04,
        "the test pose must be far from symmetric: {want}"
    );
}

#[test]
fn energy_is_conserved_with_still_joints_and_no_friction_or_damping() {
    let mut s = Scenario::default();
    s.friction.static_torque = 0.0;
    s.friction.kinetic_torque = 0.0;
    s.swing.damping = 0.0;
    s.swing.initial_body_tilt = 0.1;
    s.plan.rear_pitch_peak = 0.0;
    s.robot.box_inertia = Some(0.2);
    s.robot.forearm_inertia = Some(0.38);
    s.robot.rear_arm_inertia = Some(0.47);
    s.duration = 20.0;
    let m = s.build().unwrap();
    let mut d = m.make_data();
    let e0 = m.energy(&d);
    let mut worst: f64 = 0.0;
    let mut tilt_min: f64 = 1.0;
    for _ in 0..m.periods {
        m.step(&mut d, 0.0);
        worst = worst.max((m.energy(&d) - e0).abs());
        tilt_min = tilt_min.min(m.observe(&d).body_tilt);
    }
    // It really swings (to about −0.1 rad) and the energy stays put.
    assert!(tilt_min < -0.09, "{tilt_min}");
    assert!(
        worst < 1e-9 * e0.abs().max(1.0),
        "energy drift {worst} J of {e0} J"
    );
}

/// A tailwind step at t = 1 s whose torque about the line is `fraction` of the static limit.
fn wind_against_friction(fraction: f64) -> (antisway_sim::Summary, Contact) {
    let mut s = Scenario::default();
    s.plan.rear_pitch_peak = 0.0;
    s.friction.static_torque = 1.0;
    s.friction.kinetic_torque = 0.8;
    s.swing.damping = 5.0;
    s.duration = 3.0;
    s.wind.side = WindSide::Tail;
    s.wind.start = 1.0;
    s.wind.duration = 10.0;
    // Acting 0.78 m below the line (the box centre): torque = 0.78·F at φ = 0.
    s.wind.height_above_box = 0.0;
    s.wind.force = Some(fraction * 1.0 / 0.78);
    let m = s.build().unwrap();
    let mut d = m.make_data();
    for _ in 0..m.periods {
        m.step(&mut d, 0.0);
    }
    let contact = d.contact;
    (run(&m, &mut Hold, false).summary, contact)
}

#[test]
fn stick_holds_just_below_the_limit_and_slips_just_above() {
    let (below, c_below) = wind_against_friction(0.999);
    assert_eq!(below.counters.breakaways, 0);
    assert_eq!(c_below, Contact::Stick);
    assert!(below.peak_offset_mm < 1e-9, "{}", below.peak_offset_mm);
    let (above, _) = wind_against_friction(1.001);
    assert!(above.counters.breakaways >= 1);
    assert!(above.peak_offset_mm > 1e-3, "{}", above.peak_offset_mm);
}

fn offsets(s: &Scenario, ctl: &mut dyn Controller) -> Vec<f64> {
    let m = s.build().unwrap();
    run(&m, ctl, true)
        .trace
        .unwrap()
        .iter()
        .map(|x| x.body_offset)
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn step_h_and_h_over_10_agree_within_a_micrometre() {
    for (wind, ctl) in [
        (WindSide::Tail, false),
        (WindSide::Head, false),
        (WindSide::Tail, true),
    ] {
        let mut s = paper_like();
        s.wind.side = wind;
        s.wind.force = Some(10.0);
        s.wind.height_above_box = 0.59;
        let mut fine = s.clone();
        fine.integration.substeps = 10;
        let (a, b) = if ctl {
            (offsets(&s, &mut Pd), offsets(&fine, &mut Pd))
        } else {
            (offsets(&s, &mut Hold), offsets(&fine, &mut Hold))
        };
        let d = max_diff(&a, &b);
        assert!(
            d < 1e-6,
            "{wind:?} controlled={ctl}: max |δ_h − δ_h/10| = {d} m"
        );
    }
}

/// The same with a noisy, biased angle sensor in the loop: the commanded speed jitters, the
/// wheel reverses and sticks thousands of times, and every one of those events is located
/// inside a plant step.
#[test]
fn step_h_and_h_over_10_agree_with_thousands_of_friction_events() {
    let mut s = paper_like();
    s.duration = 20.0;
    s.sensor.noise_std = 5e-4;
    s.sensor.bias = 3e-4;
    let mut fine = s.clone();
    fine.integration.substeps = 10;
    let (m, mf) = (s.build().unwrap(), fine.build().unwrap());
    let (ra, rb) = (run(&m, &mut Pd, true), run(&mf, &mut Pd, true));
    let c = ra.summary.counters;
    let events = c.breakaways + c.sticks + c.reversals;
    assert!(events > 1000, "few events: {c:?}");
    // A step whose events outrun the budget (12) is finished without locating the rest:
    // rare chattering, counted; it must stay rare.
    assert!(100 * c.unresolved_events < events, "{c:?}");
    let delta = |r: &antisway_sim::RunResult| -> Vec<f64> {
        r.trace
            .as_ref()
            .unwrap()
            .iter()
            .map(|x| x.body_offset)
            .collect()
    };
    let d = max_diff(&delta(&ra), &delta(&rb));
    eprintln!(
        "{events} events ({} steps out of budget): max |δ_h − δ_h/10| = {d:e} m",
        c.unresolved_events
    );
    assert!(d < 1e-6, "max |δ_h − δ_h/10| = {d} m with {events} events");
}

#[test]
fn the_paper_like_crossing_rises_and_returns() {
    let s = paper_like();
    let m = s.build().unwrap();
    let r = run(&m, &mut Hold, true);
    let sm = &r.summary;
    assert_eq!(sm.counters.unresolved_events, 0);
    // The independent check: θ5 = 11° with 1 N·m gives about 48.5 mm.
    assert!(
        (sm.peak_offset_mm - 48.5).abs() < 0.5,
        "{}",
        sm.peak_offset_mm
    );
    assert!(sm.peak_time_s > 18.0 && sm.peak_time_s < 24.0);
    // After θ5 returns, friction holds a residual offset of about τ_s / stiffness ≈ 5 mm.
    assert!(
        sm.final_offset_mm > 3.0 && sm.final_offset_mm < 7.0,
        "{}",
        sm.final_offset_mm
    );
    // A closed loop brings it down by far.
    let c = run(&m, &mut Pd, false).summary;
    assert!(
        c.peak_offset_mm < 0.2 * sm.peak_offset_mm,
        "{}",
        c.peak_offset_mm
    );
}

#[test]
fn same_seed_same_bits() {
    let mut s = paper_like();
    s.friction.variation = 0.3;
    s.wind.side = WindSide::Tail;
    s.wind.speed = Some(10.0);
    s.wind.turbulence_intensity = 0.2;
    s.sensor.noise_std = 1e-4;
    s.seed = 42;
    let a = offsets(&s, &mut Pd);
    let b = offsets(&s, &mut Pd);
    assert_eq!(a, b);
    s.seed = 43;
    let c = offsets(&s, &mut Pd);
    assert_ne!(a, c);
}

#[test]
fn bad_scenarios_name_the_field() {
    let e =
        Scenario::from_toml_str("duration = 41.05\n[friction]\nstatic_torqe = 1.0\n").unwrap_err();
    assert!(e.to_string().contains("static_torqe"), "{e}");
    let mut s = paper_like();
    s.friction.kinetic_torque = 2.0;
    let e = s.build().unwrap_err();
    assert!(e.to_string().contains("friction.kinetic_torque"), "{e}");
    let mut s = paper_like();
    s.duration = 41.0505;
    assert!(s.build().unwrap_err().to_string().contains("duration"));
    let mut s = paper_like();
    s.wind.side = WindSide::Tail;
    assert!(s.build().unwrap_err().to_string().contains("force"));
}

#[test]
fn builtin_scenarios_parse_and_build() {
    for (name, text) in antisway_sim::builtin::SCENARIOS {
        let s = Scenario::from_toml_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.name, name);
        s.build().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn calibrated_builtin_scenarios_reproduce_the_paper_peaks_within_2_percent() {
    use antisway_sim::calibrate::*;
    let want = [
        ("paper-calm", PAPER_CALM_MM),
        ("paper-tail", PAPER_TAIL_MM),
        ("paper-head", PAPER_HEAD_MM),
        ("paper-prototype-calm", PROTOTYPE_CALM_MM),
        ("paper-prototype-fans", PROTOTYPE_FANS_MM),
    ];
    for (name, target) in want {
        let s =
            Scenario::from_toml_str(antisway_sim::builtin::scenario_text(name).unwrap()).unwrap();
        let peak = uncontrolled_peak_mm(&s).unwrap();
        let rel = (peak - target).abs() / target;
        assert!(
            rel < 0.02,
            "{name}: {peak:.3} mm vs the paper's {target} mm ({:.2} %)",
            100.0 * rel
        );
        // The file records what calibrate achieved; the run must still agree with it.
        let rec = s.calibration["achieved_peak_mm"].as_float().unwrap();
        assert!(
            (rec - peak).abs() < 1e-3,
            "{name}: recorded {rec}, now {peak}"
        );
    }
}

/// `calibrate` of the built-in scenarios gives back their own values, bit for bit: a
/// calibrated file is a fixed point (a refit used to move `wind.height_above_box` by two
/// ulps, which reshuffled the chaotic runs of the diverging fuzzy PID in `reproduce`).
#[test]
fn calibrate_keeps_the_builtin_scenarios_as_they_are() {
    use antisway_sim::calibrate::*;
    let names = [
        "paper-calm",
        "paper-tail",
        "paper-head",
        "paper-prototype-calm",
        "paper-prototype-fans",
    ];
    let read = |n: &str| {
        Scenario::from_toml_str(antisway_sim::builtin::scenario_text(n).unwrap()).unwrap()
    };
    let before = names.map(read);
    let mut after = before.clone();
    // The files' record says they were made by `antisway calibrate --zeta 0.22`.
    assert!(before[0].calibration["command"]
        .as_str()
        .is_some_and(|c| c.ends_with("--zeta 0.22")));
    calibrate(&mut after, 0.22).unwrap();
    for (b, a) in before.iter().zip(&after) {
        for (field, x, y) in [
            (
                "plan.rear_pitch_peak",
                b.plan.rear_pitch_peak,
                a.plan.rear_pitch_peak,
            ),
            (
                "wind.height_above_box",
                b.wind.height_above_box,
                a.wind.height_above_box,
            ),
            ("swing.damping", b.swing.damping, a.swing.damping),
        ] {
            assert_eq!(x.to_bits(), y.to_bits(), "{}: {field} {x} → {y}", b.name);
        }
    }
}

#[test]
fn plans_outside_the_rear_joint_range_and_absurd_durations_are_refused() {
    let mut s = paper_like();
    s.plan.rear_pitch_peak = 3.0;
    let e = s.build().unwrap_err().to_string();
    assert!(
        e.contains("plan.rear_pitch_peak") && e.contains("rear-pitch range"),
        "{e}"
    );
    // A trajectory: the message says when it first leaves the range.
    let t = Trajectory::cubic_spline(&[0.0, 1.0, 2.0], &[0.0, 5.0, 0.0]).unwrap();
    let e = paper_like()
        .build_with(&Robot::paper(), Some(t))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("plan.trajectory") && e.contains("first at t = 0."),
        "{e}"
    );
    let mut s = paper_like();
    s.duration = 1e12;
    assert!(s
        .build()
        .unwrap_err()
        .to_string()
        .contains("control periods"));
    // Less than one control period: no run at all (it reported a peak of 0), whether the
    // duration is tiny or the rate is.
    for (duration, rate) in [(1e-9, 1000.0), (0.0004, 1000.0), (41.05, 0.01)] {
        let mut s = paper_like();
        s.duration = duration;
        s.integration.control_rate = rate;
        let e = s.build().unwrap_err().to_string();
        assert!(
            e.contains("shorter than one control period"),
            "{duration} s at {rate} Hz: {e}"
        );
    }
    // Not a whole number of periods: the suggestion is a valid duration.
    let mut s = paper_like();
    s.duration = 0.0016;
    let e = s.build().unwrap_err().to_string();
    assert!(e.contains("use e.g. 0.002 s"), "{e}");
}

#[test]
fn sensor_chain_delays_biases_and_quantises_beta() {
    // A crossing driven through the step API, once with an ideal sensor and once with a
    // 5-period latency, a bias and a coarse resolution.
    let ideal = paper_like().build().unwrap();
    let mut s = paper_like();
    s.sensor.latency = 0.005;
    s.sensor.bias = 1e-3;
    s.sensor.quantisation = 1e-4;
    let real = s.build().unwrap();
    let (mut a, mut b) = (ideal.make_data(), real.make_data());
    let mut ideal_offsets = vec![];
    let mut worst: f64 = 0.0;
    for k in 0..30_000 {
        let ma = ideal.measure(&mut a);
        let mb = real.measure(&mut b);
        ideal_offsets.push(ma.body_offset);
        assert_eq!(ma.body_offset, ideal.observe(&a).body_offset);
        if k >= 5 {
            // β five periods ago, biased and rounded, turned into δ by the upper computer.
            let beta_then = (ideal_offsets[k - 5] / 0.78).asin() + 1e-3;
            let q = 1e-4 * (beta_then / 1e-4).round();
            worst = worst.max((mb.body_offset - 0.78 * q.sin()).abs());
        }
        ideal.step(&mut a, 0.0);
        real.step(&mut b, 0.0);
    }
    // l8 = 0.78 m exactly at θ1 = 0 (the forearm is held).
    assert!(worst < 1e-12, "{worst}");
    // The plant itself does not see the sensor.
    assert_eq!(ideal.observe(&a).body_offset, real.observe(&b).body_offset);
}

#[test]
fn absurd_latency_sensor_and_table_sizes_are_refused_before_allocating() {
    let err = |s: Scenario| s.build().unwrap_err().to_string();
    // 1e9 s of latency once tried to allocate an 8 TB delay line.
    let mut s = paper_like();
    s.sensor.latency = 1e9;
    let e = err(s);
    assert!(
        e.contains("sensor.latency") && e.contains("duration"),
        "{e}"
    );
    // Longer than the run, though small.
    let mut s = paper_like();
    s.duration = 2.0;
    s.sensor.latency = 3.0;
    assert!(err(s).contains("sensor.latency"));
    // A latency within the run is fine.
    let mut s = paper_like();
    s.sensor.latency = 0.02;
    assert_eq!(s.build().unwrap().sensor.latency_periods, 20);
    for (field, v) in [
        ("sensor.quantisation", 1e300),
        ("sensor.noise_std", 1e300),
        ("sensor.noise_std", 0.5),
        ("sensor.bias", -1.0),
    ] {
        let mut s = paper_like();
        match field {
            "sensor.quantisation" => s.sensor.quantisation = v,
            "sensor.noise_std" => s.sensor.noise_std = v,
            _ => s.sensor.bias = v,
        }
        let e = err(s);
        assert!(e.contains(field) && e.contains("0.1 rad"), "{e}");
        assert!(!e.contains("000000000"), "unreadable number: {e}");
    }
    let mut s = paper_like();
    s.sensor.bias = -0.05;
    s.sensor.quantisation = 0.1;
    s.build().unwrap();
    // Friction profile / turbulence tables with billions of samples.
    let mut s = paper_like();
    s.friction.variation = 0.1;
    s.friction.variation_length = 1e-9;
    assert!(err(s).contains("friction.variation_length"));
    let mut s = paper_like();
    s.integration.control_rate = 1.0;
    s.duration = 2e5;
    s.wind.side = WindSide::Tail;
    s.wind.force = Some(10.0);
    s.wind.turbulence_intensity = 0.1;
    let e = err(s);
    assert!(e.contains("wind.turbulence_intensity"), "{e}");
}

#[test]
fn a_recorded_run_longer_than_the_trace_cap_is_an_error() {
    let mut s = paper_like();
    // 2001 s at 1 kHz: 2 001 001 samples, one period beyond the cap's 2000 s.
    s.duration = 2001.0;
    let m = s.build().unwrap();
    let e = antisway_sim::try_run(&m, &mut Hold, true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("duration") && e.contains("2000000"), "{e}");
    // Within the cap it records every control instant.
    let m = paper_like().build().unwrap();
    let r = antisway_sim::try_run(&m, &mut Hold, true).unwrap();
    assert_eq!(r.trace.unwrap().len(), m.periods + 1);
}

/// What is set to happen after the run's end is said (a wind window, a gust or the rear arm's
/// rise starting past `duration` silently did nothing), and the paper's scenarios say nothing.
#[test]
fn events_past_the_end_of_the_run_are_named() {
    for name in ["paper-calm", "paper-tail", "paper-prototype-fans"] {
        let s =
            Scenario::from_toml_str(antisway_sim::builtin::scenario_text(name).unwrap()).unwrap();
        assert!(
            s.beyond_the_run().is_empty(),
            "{name}: {:?}",
            s.beyond_the_run()
        );
    }
    let mut s =
        Scenario::from_toml_str(antisway_sim::builtin::scenario_text("paper-tail").unwrap())
            .unwrap();
    s.wind.start = 100.0;
    s.wind.gust_amplitude = 2.0;
    s.wind.gust_start = 41.05;
    s.plan.rise_start = 50.0;
    let notes = s.beyond_the_run().join("\n");
    assert!(
        notes.contains("wind.start = 100 s") && notes.contains("the wind never blows"),
        "{notes}"
    );
    assert!(notes.contains("wind.gust_start = 41.05 s"), "{notes}");
    assert!(
        notes.contains("plan.rise_start = 50 s") && notes.contains("never moves"),
        "{notes}"
    );
}

/// Values a scenario accepted although the run could not use them — a NaN measurement, a
/// servo that moved as an ideal one, a forearm driven beyond its joint, a run failing as
/// "NaN" without naming the value, a message naming another field — are refused naming
/// their own field.
#[test]
fn values_beyond_what_the_run_can_use_are_refused_by_their_field() {
    type Edit = fn(&mut Scenario);
    let cases: [(&str, Edit); 17] = [
        ("sensor.quantisation", |s| s.sensor.quantisation = 1e-320),
        ("servo.max_speed", |s| s.servo.max_speed = 1e-320),
        ("servo.time_constant", |s| s.servo.time_constant = 1e20),
        ("servo.max_angle", |s| s.servo.max_angle = 1e308),
        ("servo.max_angle", |s| s.servo.max_angle = 1.5),
        ("servo.min_angle", |s| s.servo.min_angle = -1.5),
        ("integration.control_rate", |s| {
            s.integration.control_rate = 1e308
        }),
        ("integration.control_rate", |s| {
            s.integration.control_rate = 1e-320
        }),
        ("plan.return_end", |s| s.plan.return_end = 1e308),
        ("robot.payload_mass", |s| s.robot.payload_mass = 1e308),
        ("friction.viscous", |s| s.friction.viscous = 1e308),
        ("friction.variation", |s| s.friction.variation = 1e308),
        ("swing.damping", |s| s.swing.damping = 1e308),
        ("wind.height_above_box", |s| {
            s.wind.height_above_box = -1e308
        }),
        ("wind.turbulence_intensity", |s| {
            s.wind.turbulence_intensity = 1e308
        }),
        ("wind.gust_amplitude", |s| s.wind.gust_amplitude = 1e308),
        ("wind.force", |s| {
            s.wind.side = WindSide::Tail;
            s.wind.force = Some(1e308);
        }),
    ];
    for (field, edit) in cases {
        let mut s =
            Scenario::from_toml_str(antisway_sim::builtin::scenario_text("paper-calm").unwrap())
                .unwrap();
        edit(&mut s);
        let e = match s.build() {
            Ok(_) => panic!("{field}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(e.starts_with(&format!("`{field}`")), "{field}: {e}");
        // Readable numbers only (1e308 was written out in 309 digits).
        assert!(e.len() < 400, "{field}: {e}");
    }
    // The forearm's phase of a whole crossing needs at least one control period.
    let mut s =
        Scenario::from_toml_str(antisway_sim::builtin::scenario_text("full-crossing").unwrap())
            .unwrap();
    s.plan.forearm_crossing.as_mut().unwrap().duration = Some(1e-320);
    let e = s.build_crossing().unwrap_err().to_string();
    assert!(
        e.contains("plan.forearm_crossing.duration")
            && e.contains("shorter than one control period"),
        "{e}"
    );
}

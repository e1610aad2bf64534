//! The whole crossing of Fig. 2 (rear arm, then forearm): the switch, the second phase's
//! physics and its checks.

mod common;

use antisway_control::config::ControllerKind;
use antisway_control::{Command, Controller, Measurement};
use antisway_model::{Loads, Robot};
use antisway_sim::scenario::ForearmCrossingSection;
use antisway_sim::{builtin, run, run_crossing, CrossingResult, GrippingArm, Model, Scenario};

fn full() -> Scenario {
    Scenario::from_toml_str(builtin::scenario_text("full-crossing").unwrap()).unwrap()
}

fn controller(kind: ControllerKind, model: &Model) -> Box<dyn Controller + Send> {
    common::controller(kind, model).unwrap()
}

fn cross(s: &Scenario, kind: ControllerKind) -> CrossingResult {
    let c = s.build_crossing().unwrap();
    let mut ctl = controller(kind, &c.rear_phase);
    run_crossing(&c, &mut ctl, true).unwrap()
}

#[test]
fn the_switch_keeps_the_pose() {
    for kind in [ControllerKind::None, ControllerKind::Pid] {
        let r = cross(&full(), kind);
        let sw = r.summary.switch;
        assert!(
            (sw.body_offset_after - sw.body_offset_before).abs() < 1e-6,
            "{kind:?}: δ {} → {} m",
            sw.body_offset_before,
            sw.body_offset_after
        );
        assert!((sw.time - 41.05).abs() < 1e-9);
        // The trace has the switch instant once per phase, with the same δ and θ1.
        let tr = r.trace.unwrap();
        let i = tr.iter().position(|x| x.phase == 2).unwrap();
        let (a, b) = (tr[i - 1], tr[i]);
        assert_eq!(
            (a.gripping_arm, b.gripping_arm),
            (GrippingArm::Forearm, GrippingArm::Rear)
        );
        assert_eq!(a.time, b.time);
        assert!((a.body_offset - b.body_offset).abs() < 1e-6);
        assert!((a.forearm_pitch - b.forearm_pitch).abs() < 1e-12);
        // θ5 is aligned to θ1 at the switch (its wheel onto the line).
        assert!((b.rear_pitch - a.forearm_pitch).abs() < 1e-12);
        assert_eq!(tr.len(), 2 * 41050 + 2);
        assert_eq!(r.summary.whole.samples, 2 * 41050 + 1);
    }
}

#[test]
fn uncontrolled_forearm_phase_swings_to_the_side_the_leaning_forearm_pulls() {
    // Leaning the forearm to +x moves its weight to +x: the robot turns clockwise about the
    // rear wheel and the box swings to −x, i.e. δ > 0 — as for the rear arm in phase 1.
    let r = cross(&full(), ControllerKind::None);
    let (p1, p2) = (&r.summary.rear_phase, &r.summary.forearm_phase);
    assert!(p2.max_offset_mm > 0.5 * p1.peak_offset_mm, "{p2:?}");
    assert!(p2.min_offset_mm > -1.0, "{p2:?}");
    assert!(p2.peak_time_s > 41.05 + 5.0 && p2.peak_time_s < 41.05 + 35.0);
    // The forearm followed its plan: up by the peak and back.
    let peak = full().plan.rear_pitch_peak.to_degrees();
    assert!((p2.forearm_pitch_max_deg - peak).abs() < 1e-9);
    assert!(p2.rear_pitch_max_deg.abs() < 1e-12 && p2.rear_pitch_min_deg.abs() < 1e-12);
    // Leaning the other way swings the box the other way.
    let mut s = full();
    s.plan.forearm_crossing.as_mut().unwrap().forearm_pitch_peak = Some(-s.plan.rear_pitch_peak);
    let r = cross(&s, ControllerKind::None);
    let p2 = &r.summary.forearm_phase;
    assert!(
        p2.min_offset_mm < -0.5 * r.summary.rear_phase.peak_offset_mm,
        "{p2:?}"
    );
    // Phase 1 ends with a friction-held residual δ > 0, so the start is not below −1 mm.
    assert!(p2.max_offset_mm < r.summary.switch.body_offset_before * 1e3 + 1.0);
}

#[test]
fn the_papers_pid_holds_the_forearm_phase_far_better_than_no_control() {
    let off = cross(&full(), ControllerKind::None);
    for kind in [ControllerKind::Pid, ControllerKind::FuzzyPid] {
        let on = cross(&full(), kind);
        let (a, b) = (&off.summary.forearm_phase, &on.summary.forearm_phase);
        assert!(
            b.peak_offset_mm < 0.2 * a.peak_offset_mm,
            "{kind:?}: phase 2 peak {} mm vs uncontrolled {} mm",
            b.peak_offset_mm,
            a.peak_offset_mm
        );
        // In phase 2 the controller drives the rear arm's θ5; the forearm follows its plan.
        assert!(b.rear_pitch_max_deg - b.rear_pitch_min_deg > 0.1, "{b:?}");
        assert!(on.summary.whole.peak_offset_mm <= a.peak_offset_mm);
    }
}

#[test]
fn phase_one_is_exactly_the_single_arm_run() {
    // The crossing's loop is the simulator's `run` loop: same figures for phase 1.
    let s = full();
    let c = s.build_crossing().unwrap();
    for kind in [ControllerKind::None, ControllerKind::Pid] {
        let r = run_crossing(&c, &mut controller(kind, &c.rear_phase), false).unwrap();
        let single = run(&c.rear_phase, &mut controller(kind, &c.rear_phase), false).summary;
        let p1 = &r.summary.rear_phase;
        assert_eq!(p1.peak_offset_mm, single.peak_offset_mm, "{kind:?}");
        assert_eq!(p1.final_offset_mm, single.final_offset_mm);
        assert_eq!(p1.counters, single.counters);
    }
}

#[test]
fn full_crossing_scenario_is_paper_calm_plus_the_forearm_phase() {
    // Its phase-1 fields must track paper-calm's calibration.
    let calm = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
    let mut f = full();
    assert!(f.plan.forearm_crossing.is_some());
    f.name = calm.name.clone();
    f.description = calm.description.clone();
    f.plan.forearm_crossing = None;
    f.robot.forearm_wheel_mass = None;
    f.calibration = calm.calibration.clone();
    assert_eq!(f, calm);
    // m4 sits on the line in phase 1: the full crossing's phase 1 is paper-calm's run.
    let r = cross(&full(), ControllerKind::None);
    let want = calm.calibration["achieved_peak_mm"].as_float().unwrap();
    assert!((r.summary.rear_phase.peak_offset_mm - want).abs() < 1e-3);
}

/// Counts resets and steps.
struct Counting {
    resets: usize,
    steps: usize,
}
impl Controller for Counting {
    fn step(&mut self, _: &Measurement) -> Command {
        self.steps += 1;
        Command {
            forearm_speed: 0.0,
            fault: None,
        }
    }
    fn reset(&mut self) {
        self.resets += 1;
    }
}

#[test]
fn one_controller_runs_through_both_phases_without_a_reset() {
    let c = full().build_crossing().unwrap();
    let mut ctl = Counting {
        resets: 0,
        steps: 0,
    };
    run_crossing(&c, &mut ctl, false).unwrap();
    assert_eq!(ctl.resets, 1);
    assert_eq!(ctl.steps, 2 * 41050);
}

#[test]
fn a_symmetric_robot_repeats_its_rear_phase_in_the_forearm_phase() {
    // Arms alike (no telescopic lift, equal masses, wheels and inertias): the robot seen
    // from the rear arm is the same robot, so the forearm's phase from the switch's rest
    // pose is the rear arm's phase again, started from that pose, shifted by 41.05 s.
    let mut s = full();
    s.robot.rear_wheel_distance = Some(0.61);
    s.robot.rear_arm_centroid = Some(0.32);
    s.robot.rear_arm_mass = Some(12.3);
    s.robot.forearm_wheel_mass = Some(2.5);
    s.robot.rear_arm_inertia = Some(0.3814);
    let sym = s.robot(&Robot::paper()).unwrap();
    assert_eq!(sym.for_forearm_crossing(), sym);
    let r = cross(&s, ControllerKind::None);
    let sw = r.summary.switch;
    assert_eq!(sw.forearm_pitch, 0.0);
    let mut again = s.clone();
    again.plan.forearm_crossing = None;
    again.swing.initial_body_tilt = sw.body_tilt;
    let m = again.build().unwrap();
    let single = run(&m, &mut controller(ControllerKind::None, &m), true);
    let tr = r.trace.unwrap();
    let p2: Vec<_> = tr.iter().filter(|x| x.phase == 2).collect();
    let one = single.trace.unwrap();
    assert_eq!(p2.len(), one.len());
    let worst = p2
        .iter()
        .zip(&one)
        .map(|(a, b)| (a.body_offset - b.body_offset).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "max |δ₂(t) − δ₁(t − 41.05 s)| = {worst:e} m");
    // The plan is the same up to the rounding of the shifted time.
    assert!(p2
        .iter()
        .zip(&one)
        .all(|(a, b)| (a.forearm_pitch - b.rear_pitch).abs() < 1e-12));
}

#[test]
fn bad_forearm_crossing_settings_name_the_field() {
    let expect = |edit: &dyn Fn(&mut ForearmCrossingSection), field: &str| {
        let mut s = full();
        edit(s.plan.forearm_crossing.as_mut().unwrap());
        let e = s.build_crossing().unwrap_err().to_string();
        assert!(e.contains(field), "{field}: {e}");
    };
    expect(
        &|f| f.rise_end = Some(3.0),
        "plan.forearm_crossing.rise_end",
    );
    expect(
        &|f| f.return_end = Some(20.0),
        "plan.forearm_crossing.return_end",
    );
    expect(
        &|f| f.rise_start = Some(-1.0),
        "plan.forearm_crossing.rise_start",
    );
    expect(
        &|f| f.forearm_pitch_peak = Some(1.5),
        "plan.forearm_crossing.forearm_pitch_peak",
    );
    expect(
        &|f| f.forearm_pitch_peak = Some(f64::NAN),
        "plan.forearm_crossing.forearm_pitch_peak",
    );
    expect(
        &|f| f.duration = Some(10.0005),
        "plan.forearm_crossing.duration",
    );
    expect(
        &|f| f.duration = Some(0.0),
        "plan.forearm_crossing.duration",
    );
    // A misspelt field is refused by the parser, naming it.
    let text = builtin::scenario_text("full-crossing").unwrap().replace(
        "rise_start = 5.0\nrise_end = 22.0\nreturn_end = 35.0\nduration",
        "rise_start = 5.0\nrise_end = 22.0\nreturn_end = 35.0\nlean_peak = 0.1\nduration",
    );
    let e = Scenario::from_toml_str(&text).unwrap_err().to_string();
    assert!(e.contains("lean_peak"), "{e}");
    // A scenario without the table says how to add it.
    let e = Scenario::default()
        .build_crossing()
        .unwrap_err()
        .to_string();
    assert!(e.contains("[plan.forearm_crossing]"), "{e}");
}

#[test]
fn paper_scenarios_have_no_forearm_crossing() {
    for (name, text) in builtin::SCENARIOS {
        let s = Scenario::from_toml_str(text).unwrap();
        assert_eq!(
            s.plan.forearm_crossing.is_some(),
            name == "full-crossing",
            "{name}"
        );
        // Serialising a scenario without the table does not add one.
        if s.plan.forearm_crossing.is_none() {
            assert!(!s.to_toml_string().contains("forearm_crossing"));
        }
    }
}

/// Turns the gripping arm's pitch joint at a constant speed.
struct Creep;
impl Controller for Creep {
    fn step(&mut self, _: &Measurement) -> Command {
        Command {
            forearm_speed: 0.001,
            fault: None,
        }
    }
    fn reset(&mut self) {}
}

#[test]
fn a_large_alignment_at_the_switch_is_reported_and_still_keeps_the_box_in_place() {
    // θ1 creeps to 41.05 mrad (2.35°) by the switch: θ5 must jump by as much to put the
    // rear wheel on the line; the box stays where it is.
    let c = full().build_crossing().unwrap();
    let r = run_crossing(&c, &mut Creep, false).unwrap();
    let sw = r.summary.switch;
    assert!((sw.forearm_pitch - 0.04105).abs() < 1e-4, "{sw:?}");
    assert!((sw.body_offset_after - sw.body_offset_before).abs() < 1e-6);
    assert!(
        r.summary
            .notes
            .iter()
            .any(|n| n.contains("away from the forearm's pitch")),
        "{:?}",
        r.summary.notes
    );
    // In phase 2 the creep turns the rear arm: θ5 ends near 2 × 41.05 mrad.
    let p2 = &r.summary.forearm_phase;
    assert!(
        (p2.rear_pitch_max_deg.to_radians() - 0.0821).abs() < 2e-4,
        "{p2:?}"
    );
}

#[test]
fn seeded_friction_and_turbulence_run_on_through_the_forearm_phase() {
    // The prototype's along-line friction variation and fan turbulence are tabulated over
    // the whole crossing: phase 2's tables start as phase 1's and keep varying after it.
    let mut s =
        Scenario::from_toml_str(builtin::scenario_text("paper-prototype-fans").unwrap()).unwrap();
    s.plan.forearm_crossing = Some(ForearmCrossingSection::default());
    s.wind.fan_centre = 41.05; // blow across the switch
    let c = s.build_crossing().unwrap();
    let (a, b) = (&c.rear_phase, &c.forearm_template);
    for k in 0..3000 {
        let t = k as f64 * 0.013;
        assert_eq!(a.friction.factor(t), b.friction.factor(t), "t = {t}");
        assert_eq!(a.wind.force(t), b.wind.force(t), "t = {t}");
    }
    let later: Vec<f64> = (0..4000)
        .map(|k| b.friction.factor(41.05 + k as f64 * 0.01))
        .collect();
    let spread = later.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - later.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 0.05, "friction factor spread in phase 2: {spread}");
    let gusts: Vec<f64> = (1..1000)
        .map(|k| b.wind.force(41.05 + k as f64 * 0.01))
        .collect();
    assert!(gusts.windows(2).any(|w| w[0] != w[1]));
    // And the whole crossing runs with them.
    let mut ctl = controller(ControllerKind::None, &c.rear_phase);
    let r = run_crossing(&c, &mut ctl, false).unwrap();
    assert!(r.summary.forearm_phase.peak_offset_mm > 10.0);
    assert_eq!(r.summary.whole.counters.unresolved_events, 0);
}

#[test]
fn frictionless_slow_forearm_crossing_settles_on_the_static_solution_about_the_rear_wheel() {
    let mut s = full();
    s.friction.static_torque = 0.0;
    s.friction.kinetic_torque = 0.0;
    s.swing.damping = 40.0; // ζ ≈ 0.5
                            // The forearm leans very slowly (over 59 s) to 0.2 rad; its return is slower still
                            // (over ~10⁶ s), so at the end of the 90 s phase it is almost held.
    s.plan.forearm_crossing = Some(ForearmCrossingSection {
        forearm_pitch_peak: Some(0.2),
        rise_start: Some(1.0),
        rise_end: Some(60.0),
        return_end: Some(1_000_060.0),
        duration: Some(90.0),
    });
    let r = cross(&s, ControllerKind::None);
    let last = *r.trace.unwrap().last().unwrap();
    assert_eq!(last.phase, 2);
    assert!((last.forearm_pitch - 0.2).abs() < 1e-3, "{last:?}");
    // The robot hangs from the rear wheel, seen from the rear arm: gripping pitch θ5,
    // moving pitch θ1.
    let robot = s.robot(&Robot::paper()).unwrap().for_forearm_crossing();
    let want = robot
        .static_equilibrium(last.rear_pitch, last.forearm_pitch, Loads::NONE)
        .unwrap()
        .body_offset;
    let bisect = common::static_offset(&robot, last.rear_pitch, last.forearm_pitch);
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
    // Hanging from the forearm's wheel at this pose would be a different balance.
    let wrong = s
        .robot(&Robot::paper())
        .unwrap()
        .static_equilibrium(last.forearm_pitch, last.rear_pitch, Loads::NONE)
        .unwrap()
        .body_offset;
    assert!((wrong - want).abs() > 0.01, "{wrong} vs {want}");
}

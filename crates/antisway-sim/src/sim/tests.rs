//! The simulator's internals tested against each other: the fast path against the general
//! step, the event searches, the caches, the run loops.

use super::*;
use crate::{builtin, calibrate::HoldStill, Scenario};

/// A proportional–derivative law on δ that keeps the joint moving (so the servo, the
/// stick/slip events and the forearm's anchors are all exercised).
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

fn offsets(m: &Model, ctl: &mut dyn Controller, fast: bool) -> (Vec<f64>, Counters) {
    offsets_with(m, ctl, |d| d.fast.enabled = fast)
}

/// δ at every control instant and the counters, with `setup` applied to the run's data.
fn offsets_with(
    m: &Model,
    ctl: &mut dyn Controller,
    setup: impl FnOnce(&mut Data),
) -> (Vec<f64>, Counters) {
    let mut d = m.make_data();
    setup(&mut d);
    let mut out = vec![];
    for _ in 0..m.periods {
        let meas = m.measure(&mut d);
        out.push(m.observe(&d).body_offset);
        let c = ctl.step(&meas);
        m.step(&mut d, c.forearm_speed);
    }
    (out, d.counters)
}

fn model(name: &str) -> Model {
    Scenario::from_toml_str(builtin::scenario_text(name).unwrap())
        .unwrap()
        .build()
        .unwrap()
}

#[test]
fn the_fast_path_agrees_with_the_general_step() {
    let mut three = Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
    three.integration.substeps = 3;
    three.duration = 12.0;
    let cases = [
        ("paper-tail", model("paper-tail")),
        ("paper-prototype-fans", model("paper-prototype-fans")),
        ("paper-tail, 3 substeps, 12 s", three.build().unwrap()),
    ];
    for (name, m) in &cases {
        for pd in [false, true] {
            let ctl = || -> Box<dyn Controller> {
                if pd {
                    Box::new(Pd)
                } else {
                    Box::new(HoldStill)
                }
            };
            let (fast, cf) = offsets(m, ctl().as_mut(), true);
            let (general, cg) = offsets(m, ctl().as_mut(), false);
            let worst = fast
                .iter()
                .zip(&general)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            eprintln!("{name}, pd {pd}: largest difference {worst:.2e} m");
            assert!(
                worst < 1e-9,
                "{name}, pd {pd}: fast and general differ by {worst} m"
            );
            assert_eq!(cf.breakaways, cg.breakaways, "{name}, pd {pd}");
            assert_eq!(cf.sticks, cg.sticks, "{name}, pd {pd}");
            assert_eq!(cf.plant_steps, cg.plant_steps, "{name}, pd {pd}");
        }
    }
}

/// The servo's exponential by its Taylor polynomial is libm's to an ulp on its range,
/// and libm's itself outside it.
#[test]
fn the_small_exponential_is_libms_to_an_ulp() {
    for k in 0..=10_000 {
        let x = -0.125 * k as f64 / 10_000.0;
        let (a, b) = (exp_of_negative(x), x.exp());
        assert!((a - b).abs() <= f64::EPSILON * b, "{x}: {a} vs {b}");
    }
    for x in [-0.2, -3.0, 0.5] {
        assert_eq!(exp_of_negative(x), x.exp());
    }
}

/// A zero of ψ̇ carried from the first trial by Taylor's formula is where a second RK4
/// trial puts it: a crossing with thousands of slip reversals (a noisy sensor in the
/// loop) has the same events and δ to 1e-12 m either way.
#[test]
fn the_taylor_root_gives_the_trials_result() {
    let mut sc = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
    sc.sensor.noise_std = 0.0005;
    sc.duration = 12.0;
    let m = sc.build().unwrap();
    let run = |taylor: bool| offsets_with(&m, &mut Pd, |d| d.fast.root_by_taylor = taylor);
    let ((taylor, ct), (trials, cr)) = (run(true), run(false));
    assert!(ct.reversals > 500, "{ct:?}");
    // Kinetic = static friction here, so slips that die out right after a breakaway
    // occur; each is located (they once exhausted the event budget).
    assert_eq!(ct.unresolved_events, 0, "{ct:?}");
    assert_eq!(ct, cr);
    let worst = taylor
        .iter()
        .zip(&trials)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "{} reversals: largest difference {worst:.2e} m",
        ct.reversals
    );
    assert!(worst < 1e-12, "Taylor and trials differ by {worst} m");
}

/// The tilt cache gives what the anchor gives: from the cache only for the same φ about
/// the same anchor, recomputed for another φ or after the anchor moved.
#[test]
fn the_tilt_cache_gives_the_anchors_bits() {
    let mut anchor = Anchor::new(0.01);
    let mut cache = TiltCache::EMPTY;
    for phi in [0.011, 0.0123, 0.0123, 0.009, 0.0149, 0.0151, 0.0151, 0.02] {
        let a = Anchor::near_or_new(&mut anchor, phi);
        let got = cache.get(&a, phi);
        let want = a.at(phi);
        assert_eq!(
            (got.0.to_bits(), got.1.to_bits()),
            (want.0.to_bits(), want.1.to_bits()),
            "φ = {phi}"
        );
        cache.set(&a, phi, got);
    }
    // A stale entry (same φ, another anchor) is not used.
    let far = Anchor::new(0.0);
    cache.set(&far, 0.004, (0.0, 1.0));
    let near = Anchor::new(0.003);
    assert_eq!(cache.get(&near, 0.004), near.at(0.004));
}

/// The run loop as `run` picks it (compiled for AVX2 + FMA where the CPU has them, with
/// the general plant step's FMA build) gives the portable loop's bits (with the portable
/// general step, its fused multiply-adds by libm), in every recorded signal and the
/// summary: with a noisy, biased sensor and a moving joint, so that events and the
/// general step are exercised too.
#[test]
fn the_avx2_run_loop_gives_the_portable_loops_bits() {
    let mut sc =
        Scenario::from_toml_str(builtin::scenario_text("paper-prototype-fans").unwrap()).unwrap();
    sc.sensor.noise_std = 5e-4;
    sc.sensor.bias = 3e-4;
    sc.duration = 10.0;
    let m = sc.build().unwrap();
    #[cfg(target_arch = "x86_64")]
    eprintln!("AVX2 and FMA: {}", fused_multiply_add());
    let picked = run(&m, &mut Pd, true);
    let portable = run_loop::<true>(&m, &mut Pd, Some(Vec::new()), false);
    let bits = |r: &RunResult| -> Vec<u64> {
        let mut v = vec![];
        for x in r.trace.as_ref().unwrap() {
            v.extend(
                [
                    x.time,
                    x.body_offset,
                    x.measured_offset,
                    x.swing_angle,
                    x.forearm_pitch,
                    x.rear_pitch,
                    x.forearm_speed_command,
                    x.wind_force,
                    x.friction_torque,
                    x.contact as f64,
                ]
                .map(f64::to_bits),
            );
        }
        v
    };
    assert!(picked.summary.counters.sticks > 10, "events exercised");
    assert_eq!(bits(&picked), bits(&portable));
    assert_eq!(
        format!("{:?}", picked.summary),
        format!("{:?}", portable.summary)
    );
}

/// On a parabola the quadratic Newton step lands far closer to the root than Newton's:
/// Newton's error is the curvature term q·d², this one's about 2q·d times that.
#[test]
fn the_quadratic_newton_step_beats_newtons_on_a_parabola() {
    // f(x) = −(x − r)(1 − q·(x − r)): a root at r, falling through it as ψ̇·dir does.
    let (r, q) = (3e-4, 400.0);
    let f = |x: f64| -(x - r) * (1.0 - q * (x - r));
    let df = |x: f64| -(1.0 - 2.0 * q * (x - r));
    let (x, prev) = (r - 2e-6, r - 5e-5);
    let step = newton_step(f(x), df(x), (prev, f(prev)), x);
    let plain = -f(x) / df(x);
    let (e_quad, e_plain) = ((x + step - r).abs(), (x + plain - r).abs());
    assert!(e_plain > 1e-9, "the example is curved enough: {e_plain:e}");
    assert!(
        e_quad < 1e-2 * e_plain,
        "quadratic {e_quad:e} vs Newton {e_plain:e}"
    );
    // Without an earlier point it is Newton's step.
    assert_eq!(newton_step(f(x), df(x), (x, f(x)), x), plain);
}

#[test]
fn the_hermite_guess_is_exact_for_a_cubic_swing() {
    // ψ(τ) = v0·τ + b·τ² + c·τ³ is its own Hermite interpolant: the guess is ψ̇'s root.
    let h = 1e-3;
    for &(v0, root2) in &[(0.02, 4e-4), (-0.5, 9.9e-4), (1e-6, 1e-5)] {
        // ψ̇(τ) = v0 (1 − τ/r)(1 + τ/r2) with roots r and −r2 (outside the step).
        let r = root2;
        let r2 = 3e-3;
        let rate = |t: f64| v0 * (1.0 - t / r) * (1.0 + t / r2);
        let psi =
            |t: f64| v0 * (t + t * t * (1.0 / r2 - 1.0 / r) / 2.0 - t * t * t / (3.0 * r * r2));
        let guess = hermite_rate_root(psi(h), rate(0.0), rate(h), h).unwrap();
        assert!((guess - r).abs() < 1e-15, "{guess} vs {r}");
    }
    // No sign change in the step: no root.
    assert!(hermite_rate_root(1e-5, 0.01, 0.01, 1e-3).is_none());
}

#[test]
fn a_biased_sensor_reads_l8_sin_of_beta_plus_the_bias() {
    // The addition-theorem path (noise and bias, no quantisation or latency) against
    // asin then sin, over a whole swinging crossing, for small and large biases.
    for bias in [3e-4, -0.004, 0.0099, 0.05] {
        let mut s = Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
        s.sensor.bias = bias;
        s.duration = 20.0;
        let m = s.build().unwrap();
        let mut d = m.make_data();
        let mut worst: f64 = 0.0;
        for _ in 0..m.periods {
            let core = m.observe_core(&d);
            let meas = m.measure_core(&mut d, &core);
            let l8 = core.line_to_box;
            let expect = l8 * ((core.body_offset / l8).asin() + bias).sin();
            worst = worst.max((meas.body_offset - expect).abs());
            m.step(&mut d, 0.0);
        }
        assert!(worst < 1e-15, "bias {bias}: {worst:e} m");
    }
}

#[test]
fn a_model_changed_after_its_first_run_does_not_use_stale_tables() {
    let mut m = model("paper-calm");
    run(&m, &mut HoldStill, false);
    let tail = model("paper-tail");
    m.wind = tail.wind.clone();
    m.breaks = tail.breaks.clone();
    // The stale schedule is refused (the inputs are evaluated directly), so the result
    // is the tailwind's, to rounding (the two ways round differently).
    let changed = run(&m, &mut HoldStill, false).summary.peak_offset_mm;
    let fresh = run(&tail, &mut HoldStill, false).summary.peak_offset_mm;
    assert!((changed - fresh).abs() < 1e-9, "{changed} vs {fresh} mm");
    assert!(
        (changed
            - run(&model("paper-calm"), &mut HoldStill, false)
                .summary
                .peak_offset_mm)
            .abs()
            > 1.0
    );
    // A clone starts without the cache and tabulates its own inputs.
    let c = m.clone();
    assert!(c.schedule.get().is_none());
    assert_eq!(run(&c, &mut HoldStill, false).summary.peak_offset_mm, fresh);
}

/// A wind force beyond f64's range makes the state NaN from the wind's start: the summary
/// says so and its δ statistics are NaN (the trackers' comparisons would have kept the last
/// finite peak, 26.96 mm), `try_run` refuses the run naming the instant, and the whole
/// crossing does the same; a sane run is not flagged. (A scenario refuses such a force
/// now, so the model is edited after its checks: the flag guards what they do not foresee.)
#[test]
fn a_run_whose_state_goes_non_finite_is_flagged_and_refused() {
    let mut s = Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
    s.duration = 16.0;
    s.wind.force = Some(1e308);
    assert!(s.build().unwrap_err().to_string().contains("wind.force"));
    s.wind.force = Some(10.0);
    let mut m = s.build().unwrap();
    m.wind.speed = 1e300;
    let r = crate::run(&m, &mut HoldStill, false);
    assert!(r.summary.diverged);
    assert!(r.summary.peak_offset_mm.is_nan() && r.summary.std_offset_mm.is_nan());
    match crate::try_run(&m, &mut HoldStill, true) {
        Err(SimError::Diverged(msg)) => assert!(msg.contains("at t = 15.001 s"), "{msg}"),
        other => panic!(
            "expected a diverged run, got {:?}",
            other.map(|r| r.summary)
        ),
    }
    s.wind.force = Some(10.0);
    let r = crate::run(&s.build().unwrap(), &mut HoldStill, false);
    assert!(!r.summary.diverged && r.summary.peak_offset_mm.is_finite());
    let mut whole =
        Scenario::from_toml_str(builtin::scenario_text("full-crossing").unwrap()).unwrap();
    whole.wind.force = Some(10.0);
    whole.wind.side = crate::scenario::WindSide::Tail;
    let mut c = whole.build_crossing().unwrap();
    c.rear_phase.wind.speed = 1e300;
    assert!(matches!(
        crate::run_crossing(&c, &mut HoldStill, false),
        Err(SimError::Diverged(_))
    ));
}

/// The run loop's cursor over the breaks says what comparing every break says, for breaks
/// unsorted, repeated, NaN, at period edges and within 1e-12 s of them.
#[test]
fn the_break_cursor_agrees_with_every_break() {
    let model_breaks = [
        0.0105,
        0.003,
        f64::NAN,
        0.003,
        0.004,
        0.004 + 5e-13,
        0.0075 - 2e-12,
        -1.0,
        f64::INFINITY,
        0.0041,
    ];
    for start in [0.0, 0.0015, -0.002] {
        let (period, n) = (1e-3, 20usize);
        let mut cursor = BreakCursor::new(&model_breaks);
        for k in 0..n {
            let t0 = start + k as f64 * period;
            let t1 = start + (k + 1) as f64 * period;
            let all = model_breaks.iter().any(|&x| breaks_inside(x, t0, t1));
            assert_eq!(cursor.inside(t0, t1), all, "start {start}, period {k}");
        }
    }
}

/// The schedule's one test per lookup stands for the tables' bounds checks: a step past the
/// run's last is refused, the last one is read.
#[test]
fn the_schedule_refuses_a_step_beyond_the_run() {
    let mut sc = Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
    sc.duration = 0.01;
    let m = sc.build().unwrap();
    let s = Schedule::build(&m).unwrap();
    let last = m.periods * m.substeps - 1;
    let _ = s.step_at(last);
    let _ = s.at(last, 2);
    assert!(std::panic::catch_unwind(|| s.step_at(last + 1)).is_err());
    assert!(std::panic::catch_unwind(|| s.at(last + 1, 0)).is_err());
}

/// The run loop's copies — the common run (no trace, an ideal sensor, one plant step per
/// period, a schedule), the same with a noisy, biased sensor, the general one without a
/// trace (here with a quantised, delayed sensor), and the one with a trace — give the
/// same summary bit for bit, in both the picked and the portable build.
#[test]
fn the_run_loops_copies_give_the_same_bits() {
    for (noisy, quantised) in [(false, false), (true, false), (true, true)] {
        let mut sc =
            Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
        if noisy {
            sc.sensor.noise_std = 5e-4;
            sc.sensor.bias = 3e-4;
        }
        if quantised {
            sc.sensor.quantisation = 1e-5;
            sc.sensor.latency = 0.002;
        }
        sc.duration = 20.0;
        let m = sc.build().unwrap();
        // The copy each untraced run takes.
        assert_eq!(noisy_common_run(&m), noisy && !quantised);
        assert_eq!(m.sensor.is_ideal(), !noisy);
        assert_eq!(m.sensor.latency_periods, if quantised { 2 } else { 0 });
        let summary = |r: RunResult| format!("{:?}", r.summary);
        let untraced = summary(run(&m, &mut Pd, false));
        assert_eq!(
            untraced,
            summary(run(&m, &mut Pd, true)),
            "noisy {noisy}, quantised {quantised}"
        );
        assert_eq!(
            untraced,
            summary(run_loop::<false>(&m, &mut Pd, None, false)),
            "noisy {noisy}, quantised {quantised}, portable"
        );
        assert_eq!(
            untraced,
            summary(run_loop::<true>(&m, &mut Pd, Some(Vec::new()), false)),
            "noisy {noisy}, quantised {quantised}, portable with a trace"
        );
    }
}

/// The schedule's wind and friction level are the values their own functions give at every
/// stage time (the calm steps before and after the wind's span left at 0.0 unevaluated, the
/// stage times at one step per period counted in f64): a window with a step or a ramped
/// edge, a gust before, inside or after it, the fan, at one and at three steps per period.
#[test]
fn the_schedules_inputs_are_the_functions_values() {
    use crate::scenario::WindProfile;
    let cases = [
        (0.0, None, false, 1),
        (0.0, Some(1.5), false, 1),
        (0.7, Some(4.0), false, 1),
        (0.7, Some(8.5), false, 1),
        (0.0, None, true, 1),
        (0.7, Some(1.5), false, 3),
    ];
    for (edge, gust, fan, substeps) in cases {
        let mut sc =
            Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap()).unwrap();
        sc.duration = 10.0;
        sc.integration.substeps = substeps;
        sc.friction.variation = 0.2;
        sc.wind.turbulence_intensity = 0.1;
        (sc.wind.start, sc.wind.duration, sc.wind.edge) = (3.0, 4.0, edge);
        if let Some(start) = gust {
            sc.wind.gust_amplitude = 1.5;
            (sc.wind.gust_start, sc.wind.gust_duration) = (start, 1.0);
        }
        if fan {
            sc.wind.profile = WindProfile::Fan;
            (sc.wind.fan_centre, sc.wind.fan_half_width) = (5.0, 2.5);
        }
        let m = sc.build().unwrap();
        let s = Schedule::build(&m).unwrap();
        let case = format!("edge {edge}, gust {gust:?}, fan {fan}, substeps {substeps}");
        let n = m.substeps;
        let h = m.control_period / n as f64;
        let eps = 1e-9 * h;
        let (mut calm, mut windy) = (0, 0);
        for i in 0..m.periods * n {
            let (ta, tm, tb) = m.stage_times(i, n, h);
            let (a, b) = (ta + eps, tb - eps);
            for (stage, t) in [ta, tm, tb].into_iter().enumerate() {
                let x = s.at(i, stage);
                let wind = m.wind.force(t.clamp(a, b));
                assert_eq!(x.wind.to_bits(), wind.to_bits(), "{case}: step {i}");
                let friction = m.friction.factor(t);
                assert_eq!(x.friction.to_bits(), friction.to_bits(), "{case}: step {i}");
                if wind == 0.0 {
                    calm += 1;
                } else {
                    windy += 1;
                }
            }
        }
        assert!(calm > 0 && windy > 0, "{case}: {calm} calm, {windy} windy");
    }
}

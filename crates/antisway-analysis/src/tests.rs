use super::*;
use antisway_control::{
    Controller, ControllerConfig, ControllerKind, JointLimits, Measurement, Pid,
};
use antisway_sim::{builtin, Scenario};

fn paper_pid(rate_filter: f64) -> LinearPid {
    let cfg = ControllerConfig::of_kind(ControllerKind::Pid);
    LinearPid {
        gains: cfg.pid.gains(),
        settings: cfg.pid.settings(),
        sensor_rate_filter_time: rate_filter,
        observer: None,
    }
}

/// A first-order plant 1/(s + 1) with ω as its input, for loops whose margins are known in
/// closed form.
fn first_order() -> LinearPlant {
    LinearPlant {
        regime: Regime::Slip,
        time: 0.0,
        forearm_pitch: 0.0,
        rear_pitch: 0.0,
        wind_force: 0.0,
        body_tilt: 0.0,
        body_offset: 0.0,
        states: vec!["x"],
        a: vec![vec![-1.0]],
        b: vec![1.0],
        c: vec![1.0],
        swing_inertia: 1.0,
        swing_stiffness: 1.0,
        swing_damping: 0.0,
        offset_per_pitch: 0.0,
        offset_per_tilt: 0.0,
        servo_time_constant: 0.0,
    }
}

/// A proportional law ω = −kp·δ (L = kp·P): unit scales, direction +1, no I or D.
fn proportional(kp: f64) -> LinearPid {
    LinearPid {
        gains: PidGains {
            kp,
            ki: 0.0,
            kd: 0.0,
        },
        settings: PidSettings {
            offset_scale: 1.0,
            speed_scale: 1.0,
            direction: 1.0,
            ..PidSettings::default()
        },
        sensor_rate_filter_time: 0.0,
        observer: None,
    }
}

/// L = 10/(s + 1): crossover at √99 rad/s, phase margin 180° − atan √99 less the hold's half
/// period (ωT/2), no phase crossover; a delay of 0.1 s takes 0.1·√99 rad off the margin.
#[test]
fn margins_of_a_first_order_loop_are_the_textbook_ones() {
    let t = 1e-3;
    let l = Loop::new(&first_order(), &proportional(10.0), t, 0).unwrap();
    let a = analyze(&l, Regime::Slip);
    let wc = 99f64.sqrt();
    let hz = a.margins.gain_crossover_hz.unwrap();
    assert!((hz - wc / core::f64::consts::TAU).abs() < 2e-3, "{hz}");
    let expected = 180.0 - wc.atan().to_degrees() - (wc * t / 2.0).to_degrees();
    let pm = a.margins.phase_margin_deg.unwrap();
    assert!((pm - expected).abs() < 0.05, "{pm} vs {expected}");
    assert!(a.stable);
    // Sampled, the phase reaches −180° only near the Nyquist frequency: a large gain margin.
    assert!(a.margins.gain_margin_db.is_none_or(|g| g > 30.0));

    let delayed = Loop::new(&first_order(), &proportional(10.0), t, 100).unwrap();
    let d = analyze(&delayed, Regime::Slip);
    let expected = expected - (0.1 * wc).to_degrees();
    let pm = d.margins.phase_margin_deg.unwrap();
    assert!((pm - expected).abs() < 0.05, "{pm} vs {expected}");
    assert!(d.stable);
    // Three times the gain: the crossover moves to ≈ 30 rad/s, where the delay alone costs
    // 172°; the margin turns negative and the closed loop has a pole outside the unit circle.
    let fast = analyze(
        &Loop::new(&first_order(), &proportional(30.0), t, 100).unwrap(),
        Regime::Slip,
    );
    assert!(fast.margins.phase_margin_deg.unwrap() < 0.0);
    assert!(!fast.stable && fast.spectral_radius > 1.0);
}

/// The test signal the linear laws are compared on: two sines, 2 mm and 1 mm.
fn test_offset(k: usize, t: f64) -> f64 {
    0.002 * (0.9 * k as f64 * t).sin() + 0.001 * (13.0 * k as f64 * t).cos()
}

/// Steps `real` and the linear `law` (from state `x0`) on 3 000 samples of [`test_offset`]
/// and checks that their commands agree to `tol` (relative to 1 + |ω|).
fn assert_law_is(
    law: &Discrete,
    x0: Vec<f64>,
    real: &mut dyn Controller,
    rear_pitch: Option<(f64, f64)>,
    tol: f64,
) {
    let t = law.period;
    let mut x = DVector::from_vec(x0);
    assert_eq!(x.len(), law.b.len());
    for k in 0..3000 {
        let d = test_offset(k, t);
        let m = Measurement {
            time: k as f64 * t,
            dt: t,
            body_offset: d,
            body_offset_rate: 0.0,
            forearm_pitch: 0.0,
            rear_pitch,
        };
        let w = real.step(&m).forearm_speed;
        let lin = law.c.dot(&x) + law.d * d;
        assert!(
            (w - lin).abs() < tol * (1.0 + w.abs()),
            "sample {k}: {w} vs {lin}"
        );
        x = &law.a * &x + &law.b * d;
    }
}

/// The linear PID law gives the real controller's commands sample for sample (small
/// signals: no limit cuts the speed).
#[test]
fn the_linear_law_is_the_controllers_law() {
    let t = 1e-3;
    let pid = paper_pid(0.0);
    let law = pid_law(&pid, t).unwrap();
    let limits = JointLimits {
        max_speed: 10.0,
        min_angle: -1.0,
        max_angle: 1.0,
    };
    let mut real = Pid::new(pid.gains, pid.settings, limits);
    // The bumpless start: δ_prev = δ0, ė = 0, I = −Kp·e0, so the first command is zero.
    let d0 = test_offset(0, t);
    let e0 = -pid.settings.offset_scale * d0;
    assert_law_is(
        &law,
        vec![d0, 0.0, -pid.gains.kp * e0],
        &mut real,
        None,
        1e-12,
    );
}

/// With the observer, the linear law gives the feedforward controller's commands (its plan
/// still: θ̇5 = 0, so the feedforward itself is zero) sample for sample.
#[test]
fn the_linear_law_with_the_observer_is_the_feedforward_controllers_law() {
    use antisway_control::{
        Balance, BalancePose, FeedforwardFuzzyPid, FeedforwardSettings, FuzzyPid, FuzzyPidSettings,
        ZeroSchedule,
    };
    struct Level;
    impl BalancePose for Level {
        fn balance(&mut self, _: f64, _: f64, _: f64) -> Option<Balance> {
            Some(Balance::default())
        }
    }
    let t = 1e-3;
    // (Open loop, δ not answering ω, the observer's compensation keeps adding to ω: the
    // limits are set out of its way.)
    let mut pid = paper_pid(0.0);
    pid.settings.derivative_filter_time = 0.05;
    let observer = DisturbanceObserver {
        bandwidth: 100.0,
        input_gain: -0.17,
        estimate_feedback: 0.0,
    };
    pid.observer = Some(observer);
    let law = pid_law(&pid, t).unwrap();
    let limits = JointLimits {
        max_speed: 1e12,
        min_angle: -1e12,
        max_angle: 1e12,
    };
    let fuzzy = FuzzyPidSettings {
        base_gains: pid.gains,
        ..FuzzyPidSettings::default()
    };
    let ff = FeedforwardSettings {
        feedforward_gain: 1.0,
        observer_bandwidth: observer.bandwidth,
        input_gain: observer.input_gain,
    };
    let mut real = FeedforwardFuzzyPid::new(
        FuzzyPid::new(ZeroSchedule, fuzzy, pid.settings, limits),
        Level,
        ff,
    );
    let d0 = test_offset(0, t);
    let e0 = -pid.settings.offset_scale * d0;
    // PID: δ_prev, ė, I (bumpless); observer: δ̂ = δ0, f̂ = 0, last ω = 0.
    let x0 = vec![d0, 0.0, -pid.gains.kp * e0, d0, 0.0, 0.0];
    assert_law_is(&law, x0, &mut real, Some((0.0, 0.0)), 1e-9);
}

/// ADRC as the observer with its law on the estimate and no PID: the same commands as the
/// controller.
#[test]
fn the_linear_law_is_adrcs_law() {
    use antisway_control::{Adrc, AdrcSettings};
    let t = 1e-3;
    let s = AdrcSettings {
        target_offset: 0.0,
        input_gain: -0.17,
        controller_bandwidth: 20.0,
        observer_bandwidth: 100.0,
    };
    let lin = LinearPid {
        gains: PidGains {
            kp: 0.0,
            ki: 0.0,
            kd: 0.0,
        },
        settings: PidSettings::default(),
        sensor_rate_filter_time: 0.0,
        observer: Some(DisturbanceObserver {
            bandwidth: s.observer_bandwidth,
            input_gain: s.input_gain,
            estimate_feedback: s.controller_bandwidth,
        }),
    };
    let law = pid_law(&lin, t).unwrap();
    assert_eq!(law.b.len(), 3);
    let limits = JointLimits {
        max_speed: 1e12,
        min_angle: -1e12,
        max_angle: 1e12,
    };
    let mut real = Adrc::new(s, limits);
    // δ̂ = δ0, f̂ = 0, last ω = 0, as the controller starts.
    assert_law_is(
        &law,
        vec![test_offset(0, t), 0.0, 0.0],
        &mut real,
        None,
        1e-9,
    );
}

/// paper-calm made linear enough to compare with the analysis: `duration` s, the rear arm
/// still, no Coulomb friction, the body tilted by `tilt` rad at the start; the paper's PID
/// (its configuration and its law).
fn frictionless_calm(duration: f64, tilt: f64) -> (Model, ControllerConfig, LinearPid) {
    let mut s = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
    s.duration = duration;
    s.plan.rear_pitch_peak = 0.0;
    s.friction.static_torque = 0.0;
    s.friction.kinetic_torque = 0.0;
    s.swing.initial_body_tilt = tilt;
    let model = s.build().unwrap();
    let cfg = ControllerConfig::of_kind(ControllerKind::Pid);
    let pid = LinearPid {
        gains: cfg.pid.gains(),
        settings: cfg.pid.settings(),
        sensor_rate_filter_time: model.sensor.rate_filter_time,
        observer: None,
    };
    (model, cfg, pid)
}

/// paper-calm made linear enough to compare: the rear arm still, no Coulomb friction, a small
/// initial tilt; the paper's PID in the loop. The closed loop's matrix, stepped from the
/// same start, follows the simulator's δ to a small fraction of its swing.
#[test]
fn the_closed_loop_follows_the_simulator() {
    let (model, cfg, pid) = frictionless_calm(6.0, 0.004);
    let mut ctl = antisway_control::build(
        &cfg,
        model.joint_limits(),
        model.control_period,
        Default::default(),
    )
    .unwrap();
    let trace = antisway_sim::run(&model, ctl.as_mut(), true).trace.unwrap();

    let plant = model.linearize(Regime::Slip, 0.0).unwrap();
    let l = Loop::new(&plant, &pid, model.control_period, 0).unwrap();
    let m = l.closed_loop_matrix();
    // Start: the tilt off its equilibrium, at rest; the controller's bumpless state.
    let psi_off = 0.004 - plant.body_tilt;
    let d0 = plant.c[0] * psi_off;
    assert!(
        (d0 - trace[0].body_offset).abs() < 1e-4 * d0.abs(),
        "{d0} vs {}",
        trace[0].body_offset
    );
    let e0 = -pid.settings.offset_scale * d0;
    let mut x = DVector::from_vec(vec![psi_off, 0.0, 0.0, 0.0, d0, 0.0, -pid.gains.kp * e0]);
    let peak = trace
        .iter()
        .map(|x| x.body_offset.abs())
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for sample in &trace {
        let lin = plant.body_offset + (0..4).map(|i| plant.c[i] * x[i]).sum::<f64>();
        worst = worst.max((lin - sample.body_offset).abs());
        x = &m * &x;
    }
    // (46 nm of a 3.1 mm swing when written.)
    assert!(worst < 1e-3 * peak, "worst {worst} m of a {peak} m swing");
    // And the loop is stable, as the simulated swing decays (slowly: a closed-loop pole at
    // |z| ≈ 0.99976, a 4 s time constant).
    assert!(analyze(&l, Regime::Slip).stable);
    assert!(trace.last().unwrap().body_offset.abs() < 0.5 * peak);
}

/// The sampled slip plant's swing poles are the calibrated 0.624 Hz mode with ζ = 0.22.
#[test]
fn the_sampled_plant_keeps_the_swing_mode() {
    let m = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap())
        .unwrap()
        .build()
        .unwrap();
    let p = m.linearize(Regime::Slip, 0.0).unwrap();
    let d = Discrete::zoh(&p, m.control_period).unwrap();
    let swing: Vec<Pole> =
        d.a.complex_eigenvalues()
            .iter()
            .map(|&z| Pole::from_z(z, m.control_period))
            .filter(|p| p.frequency_hz > 0.1)
            .collect();
    assert_eq!(swing.len(), 2, "{swing:?}");
    for pole in swing {
        // The damped frequency is ω_n·√(1 − ζ²); the pole's own figure is ω_n's ratio.
        let wn = p.swing_mode();
        let zeta = p.swing_damping_ratio();
        let damped_hz = wn * (1.0 - zeta * zeta).sqrt() / core::f64::consts::TAU;
        assert!(
            (pole.frequency_hz - damped_hz).abs() < 1e-6,
            "{pole:?} vs {damped_hz}"
        );
        assert!((pole.damping_ratio - zeta).abs() < 1e-6, "{pole:?}");
    }
}

#[test]
fn bad_inputs_are_named() {
    let p = first_order();
    let e = Discrete::zoh(&p, 0.0).unwrap_err().to_string();
    assert!(e.contains("period"), "{e}");
    let mut bad = proportional(1.0);
    bad.gains.kp = f64::NAN;
    let e = pid_law(&bad, 1e-3).unwrap_err().to_string();
    assert!(e.contains("pid.kp"), "{e}");
    let mut nan = first_order();
    nan.a[0][0] = f64::NAN;
    assert!(Discrete::zoh(&nan, 1e-3)
        .unwrap_err()
        .to_string()
        .contains("plant"));
}

/// The damping study's boundary is the simulator's: the frictionless swing with the paper's
/// PID, from a small tilt, grows below the boundary and decays above it.
#[test]
fn the_damping_boundary_is_the_simulators() {
    let (model, cfg, pid) = frictionless_calm(30.0, 0.001);
    let (_, boundary) = damping_study(&model, 0.0, &pid, &[0.0, 0.1, 0.2, 0.3]).unwrap();
    let boundary = boundary.unwrap();
    // |δ| over the last 5 s against the first 5 s.
    let growth = |ratio: f64| -> f64 {
        let (plant, _) = slip_loop_with_damping(&model, 0.0, &pid, ratio).unwrap();
        let mut m = model.clone();
        m.damping =
            ratio * 2.0 * (plant.swing_stiffness * plant.swing_inertia).sqrt() - m.friction.viscous;
        let mut ctl =
            antisway_control::build(&cfg, m.joint_limits(), m.control_period, Default::default())
                .unwrap();
        let tr = antisway_sim::run(&m, ctl.as_mut(), true).trace.unwrap();
        let peak = |a: f64, b: f64| {
            tr.iter()
                .filter(|x| x.time >= a && x.time < b)
                .map(|x| x.body_offset.abs())
                .fold(0.0, f64::max)
        };
        peak(25.0, 30.0) / peak(0.0, 5.0)
    };
    let (below, above) = (growth(boundary - 0.03), growth(boundary + 0.03));
    println!("boundary ζ {boundary:.4}: growth {below:.2}× below, {above:.3}× above");
    assert!(
        below > 2.0,
        "ζ = {:.3}: the swing grew {below}×",
        boundary - 0.03
    );
    assert!(
        above < 0.5,
        "ζ = {:.3}: the swing grew {above}×",
        boundary + 0.03
    );
}

/// The noise gain is the simulator's: the frictionless paper-calm swing with the paper's PID
/// and a noisy angle sensor (σ_β = 0.5 mrad, so σ ≈ 0.39 mm on the measured δ) has the
/// standard deviation of δ the closed loop predicts, within the sampling error of 290 s.
#[test]
fn the_noise_gain_is_the_simulators() {
    let (model, cfg, pid) = frictionless_calm(300.0, 0.0);
    let mut noisy = model.clone();
    let sigma_beta = 0.0005;
    noisy.sensor.noise_std = sigma_beta;
    let mut ctl = antisway_control::build(
        &cfg,
        noisy.joint_limits(),
        noisy.control_period,
        Default::default(),
    )
    .unwrap();
    let trace = antisway_sim::run(&noisy, ctl.as_mut(), true).trace.unwrap();
    let settled: Vec<f64> = trace
        .iter()
        .filter(|x| x.time > 10.0)
        .map(|x| x.body_offset)
        .collect();
    let mean = settled.iter().sum::<f64>() / settled.len() as f64;
    let std =
        (settled.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / settled.len() as f64).sqrt();
    let plant = model.linearize(Regime::Slip, 0.0).unwrap();
    let l = Loop::new(&plant, &pid, model.control_period, 0).unwrap();
    let g = l.noise_gains().unwrap();
    // The measured δ's noise: σ_β times the box's depth below the line (|∂δ/∂φ| at rest).
    let predicted = g.body_offset * sigma_beta * plant.offset_per_tilt.abs();
    println!("std δ simulated {std:.4e} m, predicted {predicted:.4e} m");
    // (0.9 % apart when written.)
    assert!(
        (std / predicted - 1.0).abs() < 0.1,
        "simulated {std} vs predicted {predicted}"
    );
}

/// Inputs the analysis cannot hold are errors naming them, not hours of eigenvalue
/// iterations: a delay line longer than MAX_DELAY_PERIODS, rates that make e^{AT} rounding.
#[test]
fn a_loop_too_long_or_too_fast_to_analyse_is_refused() {
    let t = 1e-3;
    assert!(Loop::new(&first_order(), &proportional(10.0), t, MAX_DELAY_PERIODS).is_ok());
    let e = Loop::new(
        &first_order(),
        &proportional(10.0),
        t,
        MAX_DELAY_PERIODS + 1,
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("sensor.latency: 201 control periods"),
        "{e}"
    );
    let mut fast = first_order();
    fast.a[0][0] = -1e60;
    let e = Loop::new(&fast, &proportional(10.0), t, 0).unwrap_err();
    assert!(
        e.to_string()
            .contains("rates reach 1.000e57 per control period"),
        "{e}"
    );
}

/// A matrix whose Schur form does not converge gives NaN eigenvalues, and a NaN spectral
/// radius is not taken for a stable one.
#[test]
fn eigenvalues_of_a_non_finite_matrix_are_nan() {
    let m = DMatrix::from_element(3, 3, f64::NAN);
    assert!(eigenvalues(&m).iter().all(|z| z.re.is_nan()));
    let ok = DMatrix::from_diagonal(&DVector::from_vec(vec![0.5, -0.25]));
    let mut z: Vec<f64> = eigenvalues(&ok).iter().map(|z| z.re).collect();
    z.sort_by(f64::total_cmp);
    assert_eq!(z, [-0.25, 0.5]);
}

/// Finite gains that overflow the loop's products are refused by name: the loop's poles were
/// NaN, and the NaN-dropping max made its spectral radius 0, "stable".
#[test]
fn gains_that_overflow_the_loop_are_refused() {
    let t = 1e-3;
    let mut plant = first_order();
    plant.b = vec![1e10];
    let Err(err) = Loop::new(&plant, &proportional(1e305), t, 0) else {
        panic!("an overflowing loop was built");
    };
    let err = err.to_string();
    assert!(
        err.contains("overflow f64") && err.contains("kp = 1e305"),
        "{err}"
    );
    // The largest gain that still fits builds.
    assert!(Loop::new(&plant, &proportional(1e290), t, 0).is_ok());
}

//! Behaviour of every controller on small plants whose answers are known in closed form.
use antisway_control::*;

const DT: f64 = 1e-3;
const LIMITS: JointLimits = JointLimits {
    max_speed: 0.5,
    min_angle: -0.5,
    max_angle: 0.5,
};

/// A static "kinematic" plant: δ = k·θ1 + d(t), θ̇1 = ω. The forearm turns the box
/// directly (k = ∂δ/∂θ1, m/rad), d is a disturbance offset (m).
struct StaticPlant {
    k: f64,
    forearm_pitch: f64,
}

impl StaticPlant {
    fn offset(&self, d: f64) -> f64 {
        self.k * self.forearm_pitch + d
    }
}

fn meas(t: f64, offset: f64, rate: f64, forearm_pitch: f64) -> Measurement {
    Measurement {
        time: t,
        dt: DT,
        body_offset: offset,
        body_offset_rate: rate,
        forearm_pitch,
        rear_pitch: None,
    }
}

/// Runs `c` on the static plant with disturbance `d(t)` for `t_end` s; returns (δ, θ1, ω) samples.
fn run(
    c: &mut dyn Controller,
    plant: &mut StaticPlant,
    d: impl Fn(f64) -> f64,
    t_end: f64,
) -> Vec<(f64, f64, f64)> {
    let n = (t_end / DT).round() as usize;
    let mut out = Vec::with_capacity(n);
    let mut prev = plant.offset(d(0.0));
    for i in 0..n {
        let t = i as f64 * DT;
        let off = plant.offset(d(t));
        let cmd = c.step(&meas(t, off, (off - prev) / DT, plant.forearm_pitch));
        assert!(cmd.forearm_speed.is_finite());
        prev = off;
        plant.forearm_pitch += cmd.forearm_speed * DT;
        out.push((off, plant.forearm_pitch, cmd.forearm_speed));
    }
    out
}

fn settings(direction: f64) -> PidSettings {
    PidSettings {
        direction,
        ..PidSettings::default()
    }
}

/// A PID on this plant saturates and then has its whole P term back the moment the
/// limit releases: from a 1 m disturbance it reaches θ1's limit in ≈ 1 s at full speed.
#[test]
fn conditional_integration_keeps_the_p_term_after_saturation() {
    let reach = |anti_windup| {
        let mut c = Pid::new(
            PidGains::PAPER,
            PidSettings {
                anti_windup,
                ..settings(-1.0)
            },
            LIMITS,
        );
        let mut plant = StaticPlant {
            k: -0.8,
            forearm_pitch: 0.0,
        };
        let r = run(
            &mut c,
            &mut plant,
            |t| if t < 0.01 { 0.0 } else { 1.0 },
            1.2,
        );
        r[1100].1
    };
    let cond = reach(AntiWindup::ConditionalIntegration);
    assert!(cond > 0.4999, "θ1 {cond}");
    // Back-calculation (T_t = 0.1 s) lets I cancel P and crawls at the Ki/Kp rate.
    let back = reach(AntiWindup::BackCalculation);
    assert!(back < 0.4, "θ1 {back}");
}

/// P control of δ = k·θ1 + d is δ̇ = −|k|·Kp·1000·δ: the offset decays as
/// exp(−|k|·Kp·1000·t) (discretely (1 − a·dt)^n). This pins the units: Kp in rad/s per mm.
#[test]
fn proportional_step_response_decays_at_the_predicted_rate() {
    let k = -0.8; // m/rad, the sign of the paper's robot
    let kp = 0.005; // rad/s per mm
    let mut c = Pid::new(
        PidGains {
            kp,
            ki: 0.0,
            kd: 0.0,
        },
        PidSettings {
            bumpless_start: false,
            ..settings(-1.0)
        },
        LIMITS,
    );
    let mut plant = StaticPlant {
        k,
        forearm_pitch: 0.0,
    };
    let step = 0.002; // 2 mm disturbance present from the start
    let r = run(&mut c, &mut plant, |_| step, 1.0);
    let a = -k * kp * 1000.0; // 1/s
    for &(n, _) in &[(100usize, ()), (500, ()), (999, ())] {
        let predicted = step * (1.0 - a * DT).powi(n as i32);
        let got = r[n].0;
        assert!(
            (got - predicted).abs() < 1e-9,
            "n={n}: δ={got}, predicted {predicted}"
        );
    }
}

/// The wrong direction makes the same loop diverge (until the limits stop it): the
/// direction field matters and is not silently fixed up.
#[test]
fn wrong_direction_is_positive_feedback() {
    let mut c = Pid::new(
        PidGains {
            kp: 0.005,
            ki: 0.0,
            kd: 0.0,
        },
        PidSettings {
            bumpless_start: false,
            ..settings(1.0)
        },
        LIMITS,
    );
    let mut plant = StaticPlant {
        k: -0.8,
        forearm_pitch: 0.0,
    };
    let r = run(&mut c, &mut plant, |_| 0.002, 1.0);
    assert!(r.last().unwrap().0.abs() > 0.01);
}

/// PI removes a constant disturbance completely; P alone cannot hold a ramp.
#[test]
fn integral_action_removes_a_ramp_disturbance() {
    let gains = PidGains {
        kp: 0.005,
        ki: 0.02,
        kd: 0.0,
    };
    let ramp = |t: f64| 0.001 * t; // 1 mm/s drift
    let mut pi = Pid::new(gains, settings(-1.0), LIMITS);
    let mut plant = StaticPlant {
        k: -0.8,
        forearm_pitch: 0.0,
    };
    let r = run(&mut pi, &mut plant, ramp, 6.0);
    let mut p = Pid::new(PidGains { ki: 0.0, ..gains }, settings(-1.0), LIMITS);
    let mut plant2 = StaticPlant {
        k: -0.8,
        forearm_pitch: 0.0,
    };
    let r2 = run(&mut p, &mut plant2, ramp, 6.0);
    // P: steady lag = drift / a = 1 mm/s / 4 1/s = 0.25 mm.
    let lag = r2.last().unwrap().0;
    assert!((lag - 0.00025).abs() < 2e-6, "P lag {lag}");
    assert!(
        r.last().unwrap().0.abs() < 2e-6,
        "PI {}",
        r.last().unwrap().0
    );
}

#[test]
fn bumpless_start_gives_zero_first_output() {
    let mut c = Pid::new(PidGains::PAPER, settings(-1.0), LIMITS);
    let cmd = c.step(&meas(0.0, 0.01, 0.0, 0.0));
    assert_eq!(cmd.forearm_speed, 0.0);
    // ...and then acts on the error (integral and changes).
    let cmd2 = c.step(&meas(DT, 0.01, 0.0, 0.0));
    assert!(cmd2.forearm_speed > 0.0);
}

/// Derivative on measurement: a target change gives no derivative kick.
#[test]
fn target_change_does_not_kick_the_derivative() {
    let gains = PidGains {
        kp: 0.0,
        ki: 0.0,
        kd: 1.0,
    };
    let mut c = Pid::new(gains, settings(-1.0), LIMITS);
    c.step(&meas(0.0, 0.0, 0.0, 0.0));
    let mut c2 = Pid::new(
        gains,
        PidSettings {
            target_offset: 0.01,
            ..settings(-1.0)
        },
        LIMITS,
    );
    c2.step(&meas(0.0, 0.0, 0.0, 0.0));
    let a = c.step(&meas(DT, 0.0, 0.0, 0.0)).forearm_speed;
    let b = c2.step(&meas(DT, 0.0, 0.0, 0.0)).forearm_speed;
    assert_eq!(a, b);
}

fn all_controllers(direction: f64, b0: f64) -> Vec<(&'static str, Box<dyn Controller>)> {
    let s = settings(direction);
    vec![
        ("none", Box::new(Hold) as Box<dyn Controller>),
        ("pid", Box::new(Pid::new(PidGains::PAPER, s, LIMITS))),
        (
            "fuzzy-pid",
            Box::new(FuzzyPid::new(
                ConstSchedule(0.3, 0.1, 0.01),
                FuzzyPidSettings::default(),
                s,
                LIMITS,
            )),
        ),
        (
            "feedforward-fuzzy-pid",
            Box::new(FeedforwardFuzzyPid::new(
                FuzzyPid::new(ZeroSchedule, FuzzyPidSettings::default(), s, LIMITS),
                LinearBalance(0.5),
                FeedforwardSettings::default(),
            )),
        ),
        (
            "adrc",
            Box::new(Adrc::new(
                AdrcSettings {
                    target_offset: 0.0,
                    input_gain: b0,
                    controller_bandwidth: 20.0,
                    observer_bandwidth: 80.0,
                },
                LIMITS,
            )),
        ),
    ]
}

struct ConstSchedule(f64, f64, f64);
impl GainSchedule for ConstSchedule {
    fn corrections(&mut self, _: f64, _: f64) -> GainCorrection {
        GainCorrection {
            kp: self.0,
            ki: self.1,
            kd: self.2,
        }
    }
}

/// θ1* = a·θ5: the balance of a plant δ = k·(θ1 − a·θ5).
struct LinearBalance(f64);
impl BalancePose for LinearBalance {
    fn balance(&mut self, rear: f64, _: f64, _: f64) -> Option<Balance> {
        Some(Balance {
            forearm_pitch: self.0 * rear,
            d_forearm_d_rear: self.0,
            d_forearm_d_wind: 0.0,
        })
    }
}

/// A disturbance no θ1 within ±0.5 rad can cancel (k·0.5 = 0.4 m < 1 m): every
/// controller must stay within the speed and angle limits all the same.
#[test]
fn every_controller_respects_speed_and_angle_limits() {
    for (name, mut c) in all_controllers(-1.0, -0.8) {
        let mut plant = StaticPlant {
            k: -0.8,
            forearm_pitch: 0.0,
        };
        let r = run(
            c.as_mut(),
            &mut plant,
            // Starts after the first sample: a bumpless start would otherwise absorb it.
            |t| match t {
                t if t < 0.01 => 0.0,
                t if t < 2.0 => 1.0,
                _ => -1.0,
            },
            5.0,
        );
        for &(_, th, w) in &r {
            assert!(w.abs() <= LIMITS.max_speed + 1e-12, "{name}: ω = {w}");
            assert!(
                (LIMITS.min_angle - 1e-12..=LIMITS.max_angle + 1e-12).contains(&th),
                "{name}: θ1 = {th}"
            );
        }
        if name != "none" {
            // They did push to the limits (the test exercised them).
            let top = r.iter().map(|x| x.1).fold(f64::MIN, f64::max);
            assert!(top > 0.499, "{name}: top θ1 {top}");
            let bottom = r.iter().map(|x| x.1).fold(f64::MAX, f64::min);
            assert!(bottom < -0.499, "{name}: bottom θ1 {bottom}");
        }
    }
}

#[test]
fn non_finite_measurements_give_zero_speed_and_a_fault() {
    for (name, mut c) in all_controllers(-1.0, -0.8) {
        c.step(&meas(0.0, 0.001, 0.0, 0.0));
        for bad in [
            meas(DT, f64::NAN, 0.0, 0.0),
            meas(DT, f64::INFINITY, 0.0, 0.0),
            meas(DT, 0.0, f64::NAN, 0.0),
            meas(DT, 0.0, 0.0, f64::NEG_INFINITY),
            Measurement {
                dt: 0.0,
                ..meas(DT, 0.0, 0.0, 0.0)
            },
            Measurement {
                rear_pitch: Some((f64::NAN, 0.0)),
                ..meas(DT, 0.0, 0.0, 0.0)
            },
        ] {
            let cmd = c.step(&bad);
            assert_eq!(cmd.forearm_speed, 0.0, "{name}");
            assert_eq!(cmd.fault, Some(Fault::InvalidMeasurement), "{name}");
        }
        // And the controller keeps working afterwards.
        let cmd = c.step(&meas(2.0 * DT, 0.001, 0.0, 0.0));
        assert!(cmd.forearm_speed.is_finite(), "{name}");
    }
}

/// A schedule that returns NaN cannot leak into the command.
#[test]
fn nan_schedule_gives_zero_and_a_fault() {
    let mut c = FuzzyPid::new(
        ConstSchedule(f64::NAN, 0.0, 0.0),
        FuzzyPidSettings::default(),
        settings(-1.0),
        LIMITS,
    );
    let cmd = c.step(&meas(0.0, 0.001, 0.0, 0.0));
    assert_eq!(cmd.forearm_speed, 0.0);
    assert_eq!(cmd.fault, Some(Fault::NonFiniteOutput));
}

/// The disturbance needs θ1 beyond its limit (0.6 m needs θ1 = 0.75 rad) for 3 s,
/// then drops to one the joint can cancel (0.2 m, θ1 = 0.25 rad). Without anti-windup
/// the integral stored against the limit keeps θ1 pinned there for seconds after
/// the drop; both anti-windup methods let it move at once.
#[test]
fn anti_windup_recovers_after_saturation() {
    // Well damped on the free plant (a = 4 1/s, ωn² = 3.2 1/s², ζ ≈ 1.1).
    let gains = PidGains {
        kp: 0.005,
        ki: 0.004,
        kd: 0.0,
    };
    let d = |t: f64| match t {
        t if t < 0.01 => 0.0,
        t if t < 3.0 => 0.6,
        _ => 0.2,
    };
    let recovery = |anti_windup: AntiWindup, tracking_time: f64| {
        let mut c = Pid::new(
            gains,
            PidSettings {
                anti_windup,
                tracking_time,
                ..settings(-1.0)
            },
            LIMITS,
        );
        let mut plant = StaticPlant {
            k: -0.8,
            forearm_pitch: 0.0,
        };
        let r = run(&mut c, &mut plant, d, 30.0);
        // It did saturate: θ1 at its limit just before the drop.
        assert!(r[2999].1 > 0.4999);
        let last_bad = r.iter().rposition(|x| x.0.abs() >= 0.001).unwrap();
        last_bad as f64 * DT - 3.0
    };
    let t_cond = recovery(AntiWindup::ConditionalIntegration, 0.1);
    let t_back = recovery(AntiWindup::BackCalculation, 0.05);
    let t_none = recovery(AntiWindup::BackCalculation, 1e12);
    assert!(t_none > t_back + 1.0, "{t_none} vs {t_back}");
    assert!(t_none > t_cond + 1.0, "{t_none} vs {t_cond}");
}

/// With no corrections the fuzzy PID is the PID bit for bit; constant corrections
/// act as shifted base gains.
#[test]
fn fuzzy_pid_reduces_to_pid() {
    let s = settings(-1.0);
    let d = |t: f64| 0.003 * (3.0 * t).sin();
    let mut a = Pid::new(PidGains::PAPER, s, LIMITS);
    let mut b = FuzzyPid::new(ZeroSchedule, FuzzyPidSettings::default(), s, LIMITS);
    let ra = run(
        &mut a,
        &mut StaticPlant {
            k: -0.8,
            forearm_pitch: 0.0,
        },
        d,
        2.0,
    );
    let rb = run(
        &mut b,
        &mut StaticPlant {
            k: -0.8,
            forearm_pitch: 0.0,
        },
        d,
        2.0,
    );
    assert_eq!(ra, rb);
    let shifted = PidGains {
        kp: 0.3 + 0.1,
        ki: 0.072 - 0.02,
        kd: 0.0005 + 0.001,
    };
    let mut a = Pid::new(shifted, s, LIMITS);
    let mut b = FuzzyPid::new(
        ConstSchedule(0.1, -0.02, 0.001),
        FuzzyPidSettings::default(),
        s,
        LIMITS,
    );
    let ra = run(
        &mut a,
        &mut StaticPlant {
            k: -0.8,
            forearm_pitch: 0.0,
        },
        d,
        2.0,
    );
    let rb = run(
        &mut b,
        &mut StaticPlant {
            k: -0.8,
            forearm_pitch: 0.0,
        },
        d,
        2.0,
    );
    for (x, y) in ra.iter().zip(&rb) {
        assert!((x.0 - y.0).abs() < 1e-15);
    }
}

/// `gains_in_use` reports the gains of the last sample: fixed for the PID, the schedule's for
/// a fuzzy PID (through a `Box<dyn Controller>` too), none for laws without PID gains.
#[test]
fn gains_in_use_are_the_last_samples() {
    let s = settings(-1.0);
    let pid: Box<dyn Controller> = Box::new(Pid::new(PidGains::PAPER, s, LIMITS));
    assert_eq!(pid.gains_in_use(), Some(PidGains::PAPER));
    // A schedule whose ΔKp is the error it sees (mm): the gains follow the samples.
    struct Echo;
    impl GainSchedule for Echo {
        fn corrections(&mut self, e: f64, _: f64) -> GainCorrection {
            GainCorrection {
                kp: e,
                ki: 0.0,
                kd: 0.0,
            }
        }
    }
    let mut fuzzy: Box<dyn Controller> =
        Box::new(FuzzyPid::new(Echo, FuzzyPidSettings::default(), s, LIMITS));
    assert_eq!(fuzzy.gains_in_use(), Some(PidGains::PAPER));
    for (k, offset) in [0.002, -0.004].into_iter().enumerate() {
        fuzzy.step(&meas(k as f64 * DT, offset, 0.0, 0.0));
        let g = fuzzy.gains_in_use().unwrap();
        // e = target − δ in mm.
        assert!(
            (g.kp - (PidGains::PAPER.kp - offset * 1e3)).abs() < 1e-12,
            "{g:?}"
        );
        assert_eq!(g.ki, PidGains::PAPER.ki);
    }
    fuzzy.reset();
    assert_eq!(fuzzy.gains_in_use(), Some(PidGains::PAPER));
    assert_eq!(Hold.gains_in_use(), None);
    // A recorder keeps one entry per step, the commands unchanged.
    let mut plain = FuzzyPid::new(Echo, FuzzyPidSettings::default(), s, LIMITS);
    let mut rec = GainRecorder::new(FuzzyPid::new(Echo, FuzzyPidSettings::default(), s, LIMITS));
    for k in 0..3 {
        let m = meas(k as f64 * DT, 0.001 * k as f64, 0.0, 0.0);
        assert_eq!(plain.step(&m), rec.step(&m));
    }
    assert_eq!(rec.gains.len(), 3);
    assert_eq!(rec.gains[2], plain.gains_in_use());
    rec.reset();
    assert!(rec.gains.is_empty());
    let mut held = Hold;
    let mut hold = GainRecorder::new(&mut held);
    hold.step(&meas(0.0, 0.0, 0.0, 0.0));
    assert_eq!(hold.gains, vec![None]);
}

/// The schedule sees e in mm and ec in mm/s, saturated to its domains.
#[test]
fn fuzzy_inputs_are_scaled_to_mm_and_saturated() {
    struct Spy(Vec<(f64, f64)>);
    impl GainSchedule for Spy {
        fn corrections(&mut self, e: f64, ec: f64) -> GainCorrection {
            self.0.push((e, ec));
            GainCorrection::default()
        }
    }
    let mut c = FuzzyPid::new(
        Spy(vec![]),
        FuzzyPidSettings::default(),
        PidSettings {
            derivative_filter_time: 0.0,
            ..settings(-1.0)
        },
        LIMITS,
    );
    c.step(&meas(0.0, 0.002, 0.0, 0.0)); // e = −2 mm
    c.step(&meas(DT, 0.002 + 0.000005, 0.0, 0.0)); // ec = −5 mm/s
    c.step(&meas(2.0 * DT, 0.05, 0.0, 0.0)); // e = −50 mm → −30; ec huge → −15
    assert_eq!(c.saturated_samples(), 1);
    let spy = &c_schedule(&c).0;
    assert!((spy[0].0 + 2.0).abs() < 1e-12 && spy[0].1 == 0.0);
    assert!((spy[1].0 + 2.005).abs() < 1e-9 && (spy[1].1 + 5.0).abs() < 1e-6);
    assert_eq!(spy[2], (-30.0, -15.0));

    fn c_schedule<S: GainSchedule>(c: &FuzzyPid<S>) -> &S {
        c.schedule()
    }
}

/// On δ = k·(θ1 − a·θ5) the balancing pose is θ1* = a·θ5, and the fed-forward rate
/// a·θ̇5 keeps δ at zero; the feedback alone lags the plan.
#[test]
fn feedforward_tracks_a_known_plan_exactly() {
    let (k, a) = (-0.8, 0.5);
    let plan = |t: f64| (0.2 * (1.0 - (t).cos()), 0.2 * t.sin()); // θ5, θ̇5
    let s = settings(-1.0);
    let mut ff = FeedforwardFuzzyPid::new(
        FuzzyPid::new(ZeroSchedule, FuzzyPidSettings::default(), s, LIMITS),
        LinearBalance(a),
        FeedforwardSettings::default(),
    );
    let mut fb = FuzzyPid::new(ZeroSchedule, FuzzyPidSettings::default(), s, LIMITS);
    let peak = |c: &mut dyn Controller| {
        let mut th1 = 0.0;
        let mut peak: f64 = 0.0;
        for i in 0..3000 {
            let t = i as f64 * DT;
            let (p, r) = plan(t);
            let off = k * (th1 - a * p);
            peak = peak.max(off.abs());
            let cmd = c.step(&Measurement {
                rear_pitch: Some((p, r)),
                ..meas(t, off, 0.0, th1)
            });
            th1 += cmd.forearm_speed * DT;
        }
        peak
    };
    let with = peak(&mut ff);
    let without = peak(&mut fb);
    // Sample-and-hold of ω leaves an O(dt²) error per step; far below the lag.
    assert!(with < 1e-6, "feedforward peak {with} m");
    assert!(without > 100.0 * with, "feedback-only peak {without} m");
    // Without the plan the feedforward controller flags it and runs feedback only.
    let cmd = ff.step(&meas(3.0, 0.0, 0.0, 0.0));
    assert_eq!(cmd.fault, Some(Fault::MissingPlan));
}

/// First-order plant δ̇ = b·ω + f: ADRC rejects a step in f and converges with
/// closed-loop time constant ≈ 1/ω_c, also with b0 off by a factor 2.
#[test]
fn adrc_rejects_a_step_disturbance() {
    for b0_factor in [1.0, 2.0, 0.6] {
        let b = -0.8;
        let mut c = Adrc::new(
            AdrcSettings {
                target_offset: 0.0,
                input_gain: b * b0_factor,
                controller_bandwidth: 10.0,
                observer_bandwidth: 50.0,
            },
            LIMITS,
        );
        let (mut off, mut th) = (0.0f64, 0.0);
        let mut peak: f64 = 0.0;
        for i in 0..3000 {
            let t = i as f64 * DT;
            let f = if t > 0.5 { 0.01 } else { 0.0 }; // 10 mm/s drift
            let cmd = c.step(&meas(t, off, 0.0, th));
            th += cmd.forearm_speed * DT;
            off += (b * cmd.forearm_speed + f) * DT;
            peak = peak.max(off.abs());
        }
        assert!(off.abs() < 1e-5, "b0×{b0_factor}: final δ = {off}");
        // An uncompensated drift would have moved δ by 25 mm; ADRC keeps it near
        // f/(ω_c·…) ≈ 1 mm.
        assert!(peak < 0.002, "b0×{b0_factor}: peak {peak}");
        // At rest ω = −f/b, so the observer's f̂ = f + (b − b0)·ω settles on f·b0/b.
        let expect = 0.01 * b0_factor;
        assert!(
            (c.disturbance_estimate() - expect).abs() < 1e-5,
            "b0×{b0_factor}: f̂ = {}",
            c.disturbance_estimate()
        );
    }
}

/// A law that overflows is a fault, as the PID's is (ADRC's limits made it a silent 0 or
/// the full speed).
#[test]
fn an_adrc_output_beyond_f64_is_a_fault() {
    let mut c = Adrc::new(
        AdrcSettings {
            target_offset: 0.0,
            input_gain: -1e-6,
            controller_bandwidth: 1e308,
            observer_bandwidth: 50.0,
        },
        LIMITS,
    );
    let cmd = c.step(&meas(0.0, 0.01, 0.0, 0.0));
    assert_eq!(cmd.fault, Some(Fault::NonFiniteOutput));
    assert_eq!(cmd.forearm_speed, 0.0);
}

#[test]
fn reset_restores_the_initial_behaviour() {
    for (name, mut c) in all_controllers(-1.0, -0.8) {
        let first: Vec<f64> = (0..50)
            .map(|i| {
                c.step(&meas(i as f64 * DT, 0.001 * i as f64, 0.0, 0.0))
                    .forearm_speed
            })
            .collect();
        c.reset();
        let again: Vec<f64> = (0..50)
            .map(|i| {
                c.step(&meas(i as f64 * DT, 0.001 * i as f64, 0.0, 0.0))
                    .forearm_speed
            })
            .collect();
        assert_eq!(first, again, "{name}");
    }
}

/// The feedforward controller's disturbance observer: on δ = k·(θ1 − a·θ5) + d with a
/// drift d = 5 mm/s from t = 1 s, a P-only feedback (rate |k|·Kp·1000 = 8 1/s) lags by
/// 5/8 mm; the observer (b0 = k) estimates the drift and removes the lag, while the plan
/// feedforward still holds δ at zero before the drift starts.
#[test]
fn feedforward_observer_rejects_an_unknown_step() {
    let (k, a) = (-0.8, 0.5);
    let s = settings(-1.0);
    let peak_and_residual = |observer_bandwidth: f64| {
        let mut c = FeedforwardFuzzyPid::new(
            FuzzyPid::new(
                ZeroSchedule,
                FuzzyPidSettings {
                    base_gains: PidGains {
                        kp: 0.01,
                        ki: 0.0,
                        kd: 0.0,
                    },
                    ..FuzzyPidSettings::default()
                },
                s,
                LIMITS,
            ),
            LinearBalance(a),
            FeedforwardSettings {
                observer_bandwidth,
                input_gain: k,
                ..FeedforwardSettings::default()
            },
        );
        let mut th1 = 0.0;
        let mut before: f64 = 0.0;
        let mut after = 0.0;
        let mut area = 0.0;
        for i in 0..2000 {
            let t = i as f64 * DT;
            let (p, r) = (0.1 * t, 0.1);
            let d = if t >= 1.0 { 0.005 * (t - 1.0) } else { 0.0 };
            let off = k * (th1 - a * p) + d;
            if t < 1.0 {
                before = before.max(off.abs());
            } else {
                area += off.abs() * DT;
                after = off;
            }
            let cmd = c.step(&Measurement {
                rear_pitch: Some((p, r)),
                ..meas(t, off, 0.0, th1)
            });
            th1 += cmd.forearm_speed * DT;
        }
        (before, area, after)
    };
    let (b0, area0, end0) = peak_and_residual(0.0);
    let (b1, area1, end1) = peak_and_residual(200.0);
    assert!(b0 < 1e-6 && b1 < 1e-6, "{b0} {b1}");
    assert!((end0 - 0.000625).abs() < 2e-6, "P-only lag {end0}");
    assert!(end1.abs() < 1e-6, "with observer {end1}");
    assert!(
        area1 < area0 / 10.0,
        "∫|δ| with observer {area1}, without {area0}"
    );
}

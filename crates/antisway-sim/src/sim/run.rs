//! A whole run: the control loop (sensor → controller → plant) with its statistics.

use super::*;

/// One row of a recorded run (at a control instant).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Sample {
    pub time: f64,
    pub body_offset: f64,
    pub measured_offset: f64,
    pub swing_angle: f64,
    pub forearm_pitch: f64,
    pub rear_pitch: f64,
    pub forearm_speed_command: f64,
    pub wind_force: f64,
    pub friction_torque: f64,
    pub contact: i8,
}

/// Figures of one run (true δ, sampled at every control instant including t = 0 and the end).
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    pub peak_offset_mm: f64,
    pub peak_time_s: f64,
    pub min_offset_mm: f64,
    pub max_offset_mm: f64,
    pub mean_offset_mm: f64,
    pub std_offset_mm: f64,
    pub final_offset_mm: f64,
    pub forearm_pitch_min_deg: f64,
    pub forearm_pitch_max_deg: f64,
    pub rear_pitch_max_deg: f64,
    /// Largest |θ̇1| (rad/s) and |β| (rad) at the control instants.
    pub peak_forearm_speed: f64,
    pub max_swing_angle: f64,
    pub controller_faults: usize,
    pub counters: Counters,
    pub samples: usize,
    /// The plant's state became NaN or infinite during the run (a parameter beyond what f64
    /// arithmetic holds); the δ statistics are then NaN. [`try_run`] refuses such a run.
    pub diverged: bool,
}

/// Running statistics of δ: sums shifted by the first sample (so that the variance does
/// not cancel catastrophically, and without a division per sample as Welford's needs).
#[derive(Clone, Debug)]
pub(super) struct Stats {
    pub(super) n: usize,
    pub(super) shift: f64,
    pub(super) sum: f64,
    pub(super) sum2: f64,
    pub(super) min: f64,
    pub(super) max: f64,
    pub(super) peak: f64,
    pub(super) peak_t: f64,
}

/// `*m = max(*m, x)` for the run's trackers, by one comparison (f64::max's NaN handling
/// costs several instructions per call; the trackers start from finite values, and a NaN
/// `x` leaves them unchanged either way).
#[inline(always)]
pub(super) fn raise(m: &mut f64, x: f64) {
    if x > *m {
        *m = x;
    }
}

/// `*m = min(*m, x)`, see [`raise`].
#[inline(always)]
pub(super) fn lower(m: &mut f64, x: f64) {
    if x < *m {
        *m = x;
    }
}

impl Stats {
    /// No samples yet; `first`: the first sample to come (the sums' shift, known before the
    /// run, so that no sample tests for being the first).
    pub(super) fn new(first: f64) -> Self {
        Stats {
            n: 0,
            shift: first,
            sum: 0.0,
            sum2: 0.0,
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            peak: 0.0,
            peak_t: 0.0,
        }
    }

    #[inline]
    pub(super) fn push(&mut self, t: f64, x: f64) {
        self.n += 1;
        let d = x - self.shift;
        self.sum += d;
        self.sum2 += d * d;
        lower(&mut self.min, x);
        raise(&mut self.max, x);
        if x.abs() > self.peak {
            self.peak = x.abs();
            self.peak_t = t;
        }
    }

    pub(super) fn mean(&self) -> f64 {
        self.shift + self.sum / self.n as f64
    }

    /// Whether every δ pushed was finite: a NaN or an infinity stays in the sums (the
    /// trackers' comparisons would skip it).
    pub(super) fn finite(&self) -> bool {
        self.sum.is_finite() && self.sum2.is_finite()
    }

    /// Population standard deviation.
    pub(super) fn std(&self) -> f64 {
        let n = self.n as f64;
        let m = self.sum / n;
        (self.sum2 / n - m * m).max(0.0).sqrt()
    }
}

/// The figures a run tracks over its control instants: δ's statistics, the joints'
/// extremes, the forearm's peak speed, the largest swing and the controller's faults.
#[derive(Clone, Debug)]
struct Trackers {
    st: Stats,
    /// min θ1, max θ1 and max θ5 (rad).
    th1: (f64, f64),
    th5max: f64,
    peak_speed: f64,
    /// max |δ/l8|: max |β| = its asin (asin is increasing, so one call at the end).
    max_sin_beta: f64,
    faults: usize,
}

impl Trackers {
    /// `first_offset`: δ at the run's first control instant.
    fn new(first_offset: f64) -> Self {
        Trackers {
            st: Stats::new(first_offset),
            th1: (f64::INFINITY, f64::NEG_INFINITY),
            th5max: f64::NEG_INFINITY,
            peak_speed: 0.0,
            max_sin_beta: 0.0,
            faults: 0,
        }
    }

    /// The run's figures at a control instant, and its trace (`cmd`: the command of this
    /// instant, or the last one at the run's end).
    #[inline(always)]
    fn record<const RECORD: bool>(
        &mut self,
        model: &Model,
        d: &Data,
        core: &sensor::Core,
        m: &Measurement,
        cmd: &Command,
        trace: &mut Option<Vec<Sample>>,
    ) {
        self.st.push(d.time, core.body_offset);
        lower(&mut self.th1.0, d.forearm_pitch);
        raise(&mut self.th1.1, d.forearm_pitch);
        raise(&mut self.th5max, core.rear.0);
        raise(&mut self.peak_speed, d.forearm_rate.abs());
        raise(
            &mut self.max_sin_beta,
            (core.body_offset / core.line_to_box).abs(),
        );
        if let Some(tr) = trace.as_mut().filter(|_| RECORD) {
            let o = model.observation(d, core);
            tr.push(Sample {
                time: o.time,
                body_offset: o.body_offset,
                measured_offset: m.body_offset,
                swing_angle: o.swing_angle,
                forearm_pitch: o.forearm_pitch,
                rear_pitch: o.rear_pitch,
                forearm_speed_command: cmd.forearm_speed,
                wind_force: o.wind_force,
                friction_torque: o.friction_torque,
                contact: o.contact.code(),
            });
        }
    }
}

/// Result of [`run`].
#[derive(Clone, Debug)]
pub struct RunResult {
    pub summary: Summary,
    pub trace: Option<Vec<Sample>>,
}

/// Most control instants [`try_run`] records in a trace (80 bytes each, ≈ 160 MB;
/// 2000 s at 1 kHz — fifty paper crossings).
pub const MAX_RECORDED_SAMPLES: usize = 2_000_000;

/// As [`run`], but a recorded trace longer than [`MAX_RECORDED_SAMPLES`], or one the
/// allocator cannot provide, is an error instead of exhausting the machine's memory.
/// Use this for models built from user input.
pub fn try_run(
    model: &Model,
    controller: &mut dyn Controller,
    record: bool,
) -> Result<RunResult, SimError> {
    let trace = if record {
        let n = model.periods + 1;
        let too_long = || {
            SimError::invalid(
                "duration",
                format!(
                    "{} s at {} Hz records {n} samples; a recorded run keeps at most {MAX_RECORDED_SAMPLES}: shorten the run or lower integration.control_rate",
                    model.duration(),
                    1.0 / model.control_period
                ),
            )
        };
        if n > MAX_RECORDED_SAMPLES {
            return Err(too_long());
        }
        let mut v = Vec::new();
        v.try_reserve_exact(n).map_err(|_| too_long())?;
        Some(v)
    } else {
        None
    };
    let r = run_with(model, controller, trace);
    if r.summary.diverged {
        return Err(SimError::diverged(
            r.trace.iter().flatten().map(|x| (x.time, x.body_offset)),
        ));
    }
    Ok(r)
}

/// Runs a whole crossing with `controller` in the loop at the model's control rate.
/// With `record`, every control instant is kept in the trace (see [`try_run`] for a
/// bounded version).
pub fn run(model: &Model, controller: &mut dyn Controller, record: bool) -> RunResult {
    let trace = record.then(|| Vec::with_capacity(model.periods + 1));
    run_with(model, controller, trace)
}

/// The run loop, compiled twice on x86-64: for any CPU and, picked at run time, with AVX2
/// and FMA. The whole period (fast plant step, observation, sensor) is inlined into the
/// loop; AVX's three-operand instructions save about a sixth of its instructions (most of
/// them register copies; x86-64's SSE2 baseline has two-operand forms only), and the
/// physics' fused multiply-adds (`f64::mul_add`) become one instruction each, which
/// shortens the chain of dependent operations through a plant step, the loop's real cost.
/// The results are the same bits either way: a fused multiply-add is rounded once by IEEE
/// 754 on every machine, and the portable build computes it with libm's `fma` (slower,
/// and on x86-64 CPUs without FMA — none made since 2013 — much slower, but equal).
pub(super) fn run_with(
    model: &Model,
    controller: &mut dyn Controller,
    trace: Option<Vec<Sample>>,
) -> RunResult {
    #[cfg(target_arch = "x86_64")]
    if fused_multiply_add() {
        // SAFETY (both): the CPU has AVX2 and FMA, checked just above.
        if trace.is_none() && noisy_common_run(model) {
            return unsafe { run_noisy_avx2(model, controller) };
        }
        return unsafe { run_with_avx2(model, controller, trace) };
    }
    match trace {
        Some(_) => run_loop::<true>(model, controller, trace, false),
        None => run_loop::<false>(model, controller, None, false),
    }
}

/// Whether this CPU has AVX2 and FMA, the features the fast builds of the run loop and
/// the plant step are compiled for.
#[inline(always)]
pub(super) fn fused_multiply_add() -> bool {
    #[cfg(target_arch = "x86_64")]
    return std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    false
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn run_with_avx2(
    model: &Model,
    controller: &mut dyn Controller,
    trace: Option<Vec<Sample>>,
) -> RunResult {
    match trace {
        Some(_) => run_copy::<true, false>(model, controller, trace, true),
        None => run_copy::<false, false>(model, controller, None, true),
    }
}

/// The run loop's copy for a noisy common run (see [`noisy_common_run`]), in a function of
/// its own: within `run_with_avx2` beside the other copies, the compiler lays out the
/// common run's copy less well.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline(never)]
unsafe fn run_noisy_avx2(model: &Model, controller: &mut dyn Controller) -> RunResult {
    run_copy::<false, true>(model, controller, None, true)
}

/// Whether a run of `model` without a trace is the common run (one plant step per period,
/// the schedule present, periods in order; see `run_copy`) but with a noisy sensor (any
/// bias, no quantisation or latency), as a sweep's samples have; a bias alone takes the
/// general loop. (The schedule is asked for last: the common run with an ideal sensor asks
/// nothing of it here.)
#[inline(always)]
pub(super) fn noisy_common_run(model: &Model) -> bool {
    let sn = &model.sensor;
    sn.noise_std > 0.0
        && sn.quantisation == 0.0
        && sn.latency_periods == 0
        && model.substeps == 1
        && model.control_period > 0.0
        && model.valid_schedule().is_some()
}

/// The run loop, with the copy [`run_with`] picks; `RECORD`: whether `trace` is `Some`.
#[inline(always)]
pub(super) fn run_loop<const RECORD: bool>(
    model: &Model,
    controller: &mut dyn Controller,
    trace: Option<Vec<Sample>>,
    fma: bool,
) -> RunResult {
    if !RECORD && noisy_common_run(model) {
        return run_copy::<false, true>(model, controller, None, fma);
    }
    run_copy::<RECORD, false>(model, controller, trace, fma)
}

/// The run loop; `RECORD`: whether `trace` is `Some` (the loop without a trace then has no
/// test for it); `NOISY`: the run is known to be [`noisy_common_run`] (only its copy is
/// then compiled in).
#[inline(always)]
pub(super) fn run_copy<const RECORD: bool, const NOISY: bool>(
    model: &Model,
    controller: &mut dyn Controller,
    mut trace: Option<Vec<Sample>>,
    fma: bool,
) -> RunResult {
    let mut d = model.make_data();
    // The portable loop calls the portable general step (the same bits, see `run_with`).
    d.fast.fma &= fma;
    // The schedule out of `d` for the run (read in place each period), put back below.
    let schedule = d.fast.schedule.take();
    controller.reset();
    let mut tr = Trackers::new(model.observe_core(&d).body_offset);
    // The trackers' address escapes here, so that each instant's update is made in memory
    // where it is recorded, before the controller's call (which clobbers every vector
    // register): as loop-carried values LLVM kept them across the call, spilling both them
    // and the instant's values they take (≈ 0.7 M instructions more per crossing).
    std::hint::black_box(&mut tr);
    let mut cmd = Command {
        forearm_speed: 0.0,
        fault: None,
    };
    // The periods' times in order: each period's end is the next one's start (the same
    // formula), and the input jumps by a cursor (a period length that is not positive
    // would not give increasing times: then every break is compared every period).
    let mut times = model.period_times(d.periods_done);
    // (k + 2) as f64, counted in f64: whole numbers below 2^53 are exact either way.
    let mut next_end = (d.periods_done + 2) as f64;
    let in_order = model.control_period > 0.0;
    let mut breaks = BreakCursor::new(&model.breaks);
    // Every control instant but the last: measure, control, record, step. Built three
    // times: for the common run (`$common`: no trace, one plant step per period, the
    // schedule `$sch` present, periods in order) with an ideal sensor and with a noisy one
    // (`$sensor`: noise, any bias, as a sweep's samples have), which then test none of
    // these per period, and for any other.
    macro_rules! periods {
        ($common:expr, $sensor:expr, $sch:expr) => {
            for _ in 0..model.periods {
                let core = model.observe_core(&d);
                let m = model.measure_core_known(&mut d, &core, $sensor);
                // Without a trace, the instant is recorded before the controller's call
                // (which clobbers every vector register): its values need not outlive it.
                if !RECORD {
                    tr.record::<RECORD>(model, &d, &core, &m, &cmd, &mut trace);
                }
                cmd = controller.step(&m);
                if cmd.fault.is_some() {
                    tr.faults += 1;
                }
                if RECORD {
                    tr.record::<RECORD>(model, &d, &core, &m, &cmd, &mut trace);
                }
                let (t0, t1) = times;
                let jump = if $common || in_order {
                    breaks.inside(t0, t1)
                } else {
                    model.breaks.iter().any(|&x| breaks_inside(x, t0, t1))
                };
                model.step_inline(&mut d, $sch, cmd.forearm_speed, times, jump, $common);
                times = (t1, model.start_time + next_end * model.control_period);
                next_end += 1.0;
            }
        };
    }
    match schedule.as_deref() {
        Some(sc) if NOISY => periods!(true, SensorKnown::NoiseAndBias, Some(sc)),
        // (`noisy_common_run` asked for the schedule: it is there.)
        None if NOISY => unreachable!("a noisy common run has a schedule"),
        Some(sc)
            if !RECORD
                && d.fast.ideal_sensor
                && d.fast.enabled
                && model.substeps == 1
                && in_order =>
        {
            periods!(true, SensorKnown::Ideal, Some(sc))
        }
        sch => periods!(false, SensorKnown::Unknown, sch),
    }
    // The run's end: measured (the sensor's state advances as at every instant) and recorded.
    let core = model.observe_core(&d);
    let m = model.measure_core(&mut d, &core);
    tr.record::<RECORD>(model, &d, &core, &m, &cmd, &mut trace);
    d.fast.schedule = schedule;
    let st = &tr.st;
    let max_beta = tr.max_sin_beta.min(1.0).asin();
    let o = model.observe(&d);
    let deg = 180.0 / core::f64::consts::PI;
    // A diverged run's statistics are NaN, not the last finite ones.
    let diverged = !st.finite();
    let or_nan = |x: f64| if diverged { f64::NAN } else { x };
    RunResult {
        summary: Summary {
            peak_offset_mm: or_nan(st.peak * 1e3),
            peak_time_s: or_nan(st.peak_t),
            min_offset_mm: or_nan(st.min * 1e3),
            max_offset_mm: or_nan(st.max * 1e3),
            mean_offset_mm: st.mean() * 1e3,
            std_offset_mm: or_nan(st.std() * 1e3),
            final_offset_mm: o.body_offset * 1e3,
            forearm_pitch_min_deg: tr.th1.0 * deg,
            forearm_pitch_max_deg: tr.th1.1 * deg,
            rear_pitch_max_deg: tr.th5max * deg,
            peak_forearm_speed: tr.peak_speed,
            max_swing_angle: max_beta,
            controller_faults: tr.faults,
            counters: d.counters,
            samples: st.n,
            diverged,
        },
        trace,
    }
}

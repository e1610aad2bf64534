//! The time-only inputs (rear-arm plan, wind, friction level) tabulated on every stage time
//! of a run, built once per model and shared by its runs.

use super::*;

/// The inputs that depend on time only, at one stage time of a plant step.
#[derive(Clone, Copy, Debug)]
pub(super) struct TimeInputs {
    /// θ5, θ̇5, θ̈5 and sin/cos θ5.
    pub(super) rear: JointState,
    pub(super) sin5: f64,
    pub(super) cos5: f64,
    /// Wind force (N), read inside the plant step the stage belongs to.
    pub(super) wind: f64,
    /// Friction level factor (1 without a profile).
    pub(super) friction: f64,
}

/// The time-only inputs of one plant step's three stages (0 start, 1 middle, 2 end): the
/// schedule's rows by reference, read where each stage uses them (the values of all three
/// taken up front stayed live, and were spilled, across the step), or evaluated for the
/// step without a schedule.
#[derive(Clone, Copy, Debug)]
pub(super) enum StepInputs<'a> {
    /// Three rows each of the plan and the friction level, and the step's wind.
    Scheduled {
        rear: &'a [[f64; 5]; 3],
        wind: &'a [f64; 3],
        friction: &'a [f64],
    },
    Evaluated([TimeInputs; 3]),
}

impl StepInputs<'_> {
    /// Stage `k` (0 start, 1 middle, 2 end).
    #[inline(always)]
    pub(super) fn stage(&self, k: usize) -> TimeInputs {
        match self {
            StepInputs::Scheduled {
                rear,
                wind,
                friction,
            } => TimeInputs::from_row(rear[k], wind[k], friction[k]),
            StepInputs::Evaluated(x) => x[k],
        }
    }
}

/// See [`Model::schedule`]: the rear-arm plan, the wind and the friction level at every
/// stage time of every plant step of the run (stage q = 2i start, 2i + 1 middle, 2i + 2 end
/// of plant step i). A step's start and the previous step's end share the plan entry; the
/// wind has its own entry per stage and step because a step-edged wind is read inside
/// the step (so the entries at a shared instant may differ).
#[derive(Debug)]
pub(crate) struct Schedule {
    /// What the tables were made from: a model whose public fields were changed after its
    /// first run (or a changed clone of it) does not match, and evaluates its inputs directly.
    key: ScheduleKey,
    /// θ5, θ̇5, θ̈5, sin θ5, cos θ5 at stage q (shared with every model of a clone of
    /// the same trajectory on the same grid).
    rear: crate::plan::RearTable,
    /// Wind force at (start, middle, end) of plant step i; empty: no wind.
    wind: Vec<[f64; 3]>,
    /// Friction factor at stage q; empty: constant 1.
    friction: Vec<f64>,
    /// Plant steps tabulated. The tables' lengths are checked against it when the schedule
    /// is made (`rear` and a non-empty `friction` 2·steps + 1 (0 for no steps), a non-empty
    /// `wind` steps),
    /// and nothing changes them after: a step index below it is within every table.
    steps: usize,
}

/// The model's fields a [`Schedule`] depends on.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ScheduleKey {
    pub(super) start_time: f64,
    pub(super) control_period: f64,
    pub(super) substeps: usize,
    pub(super) periods: usize,
    pub(super) rear_plan: Trajectory,
    pub(super) wind: Wind,
    pub(super) friction: Friction,
}

impl ScheduleKey {
    /// Whether `m` has the fields this key was made from (compared in place, no copies).
    pub(super) fn matches(&self, m: &Model) -> bool {
        self.start_time == m.start_time
            && self.control_period == m.control_period
            && self.substeps == m.substeps
            && self.periods == m.periods
            && self.rear_plan == m.rear_plan
            && self.wind == m.wind
            && self.friction == m.friction
    }

    pub(super) fn of(m: &Model) -> Self {
        ScheduleKey {
            start_time: m.start_time,
            control_period: m.control_period,
            substeps: m.substeps,
            periods: m.periods,
            rear_plan: m.rear_plan.clone(),
            wind: m.wind.clone(),
            friction: m.friction.clone(),
        }
    }
}

/// Longest run (plant steps) whose inputs are tabulated: 2 M steps ≈ 160 MB of plan entries.
pub(super) const MAX_SCHEDULED_STEPS: usize = 2_000_000;

impl Schedule {
    /// The tables of `m`'s run. Out of line: it runs once per model, and a profile then
    /// shows its cost under its name (tools/sweep_budget.py reads it there).
    #[inline(never)]
    pub(super) fn build(m: &Model) -> Option<Schedule> {
        let n = m.substeps.max(1);
        let steps = m.periods.checked_mul(n)?;
        if steps > MAX_SCHEDULED_STEPS {
            return None;
        }
        let h = m.control_period / n as f64;
        let grid = (
            m.start_time.to_bits(),
            m.control_period.to_bits(),
            n,
            m.periods,
        );
        let rear = m.rear_plan.table(grid, || {
            let mut rear = Vec::with_capacity(2 * steps + 1);
            let mut hint = 0;
            // sin/cos θ5 by the series about an anchor set from libm (as in the run
            // itself): the plan moves slowly, so libm is called about once per 5 mrad.
            let mut anchor = Anchor::new(m.rear_plan.eval(m.start_time, &mut hint).angle);
            let mut push = |t: f64, rear: &mut Vec<[f64; 5]>| {
                let r = m.rear_plan.eval(t, &mut hint);
                let (s5, c5) = Anchor::near_or_new(&mut anchor, r.angle).at(r.angle);
                rear.push([r.angle, r.rate, r.accel, s5, c5]);
            };
            for i in 0..steps {
                let (ta, tm, tb) = m.stage_times(i, n, h);
                if i == 0 {
                    push(ta, &mut rear);
                }
                push(tm, &mut rear);
                push(tb, &mut rear);
            }
            rear
        });
        let windy = m.wind.sign != 0.0;
        let profiled = m.friction.profile.is_some();
        // Sized and zeroed up front (a sweep builds these for every sample: megabytes, no
        // regrowth), so that a calm step's wind is already there.
        let stages = if steps == 0 { 0 } else { 2 * steps + 1 };
        let mut wind = if windy {
            vec![[0.0; 3]; steps]
        } else {
            Vec::new()
        };
        let mut friction = if profiled {
            vec![0.0; stages]
        } else {
            Vec::new()
        };
        // Compiled for one step per period and for any (each loop then inlines its step).
        if n == 1 {
            fill_inputs::<true>(m, steps, h, &mut friction, &mut wind);
        } else {
            fill_inputs::<false>(m, steps, h, &mut friction, &mut wind);
        }
        // (A run of no steps has empty tables.)
        if rear.len() != stages
            || !(wind.is_empty() || wind.len() == steps)
            || !(friction.is_empty() || friction.len() == stages)
        {
            return None;
        }
        Some(Schedule {
            key: ScheduleKey::of(m),
            rear,
            wind,
            friction,
            steps,
        })
    }

    /// The three stages of plant step `i`, by reference into the tables (one bounds check
    /// per table, not one per stage).
    #[inline(always)]
    pub(super) fn step_at(&self, i: usize) -> StepInputs<'_> {
        if i >= self.steps {
            beyond_the_schedule(i, self.steps);
        }
        let q = 2 * i;
        // SAFETY: i < steps, so q + 3 ≤ 2·steps + 1 = the length of `rear` and of a non-empty
        // `friction`, and i < the length of a non-empty `wind` (see `steps`). One test for
        // the three tables instead of a bounds check each.
        let rear = unsafe { self.rear.get_unchecked(q..q + 3) }
            .try_into()
            .expect("three rows");
        let wind = if self.wind.is_empty() {
            &[0.0; 3]
        } else {
            unsafe { self.wind.get_unchecked(i) }
        };
        let friction = if self.friction.is_empty() {
            &[1.0; 3]
        } else {
            unsafe { self.friction.get_unchecked(q..q + 3) }
        };
        StepInputs::Scheduled {
            rear,
            wind,
            friction,
        }
    }

    /// Stage `stage` (0 start, 1 middle, 2 end) of plant step `i`.
    #[inline(always)]
    pub(super) fn at(&self, i: usize, stage: usize) -> TimeInputs {
        if i >= self.steps || stage > 2 {
            beyond_the_schedule(i, self.steps);
        }
        let q = 2 * i + stage;
        // SAFETY: i < steps and stage ≤ 2, so q < 2·steps + 1 (see `step_at`).
        let wind = if self.wind.is_empty() {
            0.0
        } else {
            unsafe { self.wind.get_unchecked(i)[stage] }
        };
        let friction = if self.friction.is_empty() {
            1.0
        } else {
            unsafe { *self.friction.get_unchecked(q) }
        };
        TimeInputs::from_row(unsafe { *self.rear.get_unchecked(q) }, wind, friction)
    }
}

/// The friction level and the wind of [`Schedule::build`] into their zeroed tables (empty:
/// none), for `ONE`: one plant step per period (else `m.substeps`) of length `h`.
#[inline(always)]
fn fill_inputs<const ONE: bool>(
    m: &Model,
    steps: usize,
    h: f64,
    friction: &mut [f64],
    wind: &mut [[f64; 3]],
) {
    let n = if ONE { 1 } else { m.substeps.max(1) };
    let windy = !wind.is_empty();
    if let Some(profile) = m.friction.profile.as_ref().filter(|_| steps > 0) {
        // (`Friction::factor`'s values, the profile walked along the stage times.)
        let mut walk = profile.walk();
        friction[0] = walk.at(m.stage_times(0, n, h).0);
        m.for_each_step::<ONE>(0..steps, n, h, |i, _, tm, tb| {
            friction[2 * i + 1] = walk.at(tm);
            friction[2 * i + 2] = walk.at(tb);
        });
    }
    if windy {
        // Outside this span the wind force is 0.0 (the value it returns there).
        let (on, off) = m.wind.calm_outside();
        // At one step per period (of positive length) those times increase with i: the
        // steps wholly before `on` are a prefix, those wholly from `off` a suffix, and
        // their wind (0.0) is there already.
        let live = if ONE && m.control_period > 0.0 {
            let at = |i: usize| {
                let (ta, tm, tb) = m.stage_times(i, n, h);
                wind_times(ta, tm, tb, h)
            };
            let calm_before = |i: usize| at(i).2 < on;
            let calm_after = |i: usize| at(i).0 >= off;
            let first = prefix_len(0..steps, calm_before);
            first..prefix_len(first..steps, |i| !calm_after(i))
        } else {
            0..steps
        };
        match m.wind.turbulence.as_ref() {
            // (`Wind::force`'s values, the turbulence walked along the stage times.)
            Some(table) => {
                let mut walk = table.walk();
                fill_wind::<ONE>(m, wind, live, (n, h), (on, off), |_, t| walk.at(t))
            }
            None => fill_wind::<ONE>(m, wind, live, (n, h), (on, off), |table, t| table.at(t)),
        }
    }
}

/// The times the wind force is read at in a plant step with these stage times (in order):
/// inside the step's own span, for a wind that jumps at a step's edge.
#[inline(always)]
fn wind_times(ta: f64, tm: f64, tb: f64, h: f64) -> (f64, f64, f64) {
    let eps = 1e-9 * h;
    let (a, b) = (ta + eps, tb - eps);
    (ta.clamp(a, b), tm.clamp(a, b), tb.clamp(a, b))
}

/// The wind force of the steps `live` into `wind`, outside the calm span (`on`, `off`) of
/// [`Wind::calm_outside`]; `turbulence`: the turbulence table's value at t.
#[inline(always)]
fn fill_wind<const ONE: bool>(
    m: &Model,
    wind: &mut [[f64; 3]],
    live: std::ops::Range<usize>,
    (n, h): (usize, f64),
    (on, off): (f64, f64),
    mut turbulence: impl FnMut(&Table, f64) -> f64,
) {
    m.for_each_step::<ONE>(live, n, h, |i, ta, tm, tb| {
        let (ca, cm, cb) = wind_times(ta, tm, tb, h);
        // (Calm steps inside `live` at several steps per period.)
        if !(cb < on || ca >= off) {
            wind[i] = [
                m.wind.force_by(ca, &mut turbulence),
                m.wind.force_by(cm, &mut turbulence),
                m.wind.force_by(cb, &mut turbulence),
            ];
        }
    });
}

/// The first i of `range` for which `holds` does not (its end if none), for a `holds` that
/// is true on a prefix of the range and false after: by bisection.
fn prefix_len(range: std::ops::Range<usize>, holds: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (range.start, range.end);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if holds(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// A plant step past the schedule's last (a model stepped beyond its run): the panic the
/// tables' bounds checks gave.
#[cold]
#[inline(never)]
fn beyond_the_schedule(i: usize, steps: usize) -> ! {
    panic!("plant step {i} is beyond the {steps} steps of the run's schedule")
}

impl TimeInputs {
    /// From a row of the rear-arm table (θ5, θ̇5, θ̈5, sin θ5, cos θ5), the wind force and
    /// the friction level.
    #[inline(always)]
    pub(super) fn from_row(r: [f64; 5], wind: f64, friction: f64) -> Self {
        TimeInputs {
            rear: JointState {
                angle: r[0],
                rate: r[1],
                accel: r[2],
            },
            sin5: r[3],
            cos5: r[4],
            wind,
            friction,
        }
    }
}

impl Model {
    /// The schedule of time-only inputs, built at the first run of this model; None when
    /// the run is too long to tabulate or the model was changed since the schedule was made
    /// (then the fast path evaluates the inputs directly). Checked once per run.
    pub(super) fn valid_schedule(&self) -> Option<std::sync::Arc<Schedule>> {
        let sc = self
            .schedule
            .get_or_init(|| Schedule::build(self).map(std::sync::Arc::new))
            .as_ref()?;
        sc.key.matches(self).then(|| sc.clone())
    }

    /// `f(i, start, middle, end)` for the plant steps i of `range` in order, with the stage
    /// times of [`Model::stage_times`]; at one step per period (`ONE`, `n` = 1) the
    /// period's index is counted in f64 (exact for whole numbers below 2^53) and each
    /// step's start is the last one's end (the same expression), without the integer
    /// conversions.
    #[inline(always)]
    pub(super) fn for_each_step<const ONE: bool>(
        &self,
        range: std::ops::Range<usize>,
        n: usize,
        h: f64,
        mut f: impl FnMut(usize, f64, f64, f64),
    ) {
        if !ONE {
            for i in range {
                let (ta, tm, tb) = self.stage_times(i, n, h);
                f(i, ta, tm, tb);
            }
            return;
        }
        let mut ta = self.start_time + range.start as f64 * self.control_period;
        let mut next_index = (range.start + 1) as f64;
        for i in range {
            let tb = self.start_time + next_index * self.control_period;
            f(i, ta, ta + 0.5 * (tb - ta), tb);
            ta = tb;
            next_index += 1.0;
        }
    }

    /// Stage times of plant step `i` (global index, `n` steps per period): start, middle, end.
    #[inline(always)]
    pub(super) fn stage_times(&self, i: usize, n: usize, h: f64) -> (f64, f64, f64) {
        let (k, s) = (i / n, i % n);
        let t0 = self.start_time + k as f64 * self.control_period;
        let ta = if s == 0 { t0 } else { t0 + s as f64 * h };
        let tb = if s + 1 == n {
            self.start_time + (k + 1) as f64 * self.control_period
        } else {
            t0 + (s + 1) as f64 * h
        };
        (ta, ta + 0.5 * (tb - ta), tb)
    }

    /// The time-only inputs at stage `stage` (0 start, 1 middle, 2 end) of plant step `i`,
    /// at time `t`, from the schedule or evaluated.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn time_inputs(
        &self,
        d: &mut Data,
        sch: Option<&Schedule>,
        i: usize,
        stage: usize,
        t: f64,
        span: Span,
    ) -> TimeInputs {
        if let Some(sc) = sch {
            return sc.at(i, stage);
        }
        let rear = self.rear_plan.eval(t, &mut d.plan_hint);
        let a5 = Anchor::near_or_new(&mut d.anchors[1], rear.angle);
        let (sin5, cos5) = a5.at(rear.angle);
        TimeInputs {
            rear,
            sin5,
            cos5,
            wind: self.wind.force(t.clamp(span.0, span.1)),
            friction: self.friction.factor(t),
        }
    }
}

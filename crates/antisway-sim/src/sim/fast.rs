//! The fast path: a control period whose plant steps stick or slip throughout, with the
//! time-only inputs from the schedule and each step's start inputs reused from the last
//! step's end. A step with a friction event in it goes to the general step (`events`).

use super::*;

/// What the fast slip step did.
#[derive(Clone, Copy, Debug)]
pub(super) enum FastSlip {
    /// Took the step.
    Taken,
    /// Left it to the general step.
    General,
    /// Integrated the whole step and found ψ̇ changing sign: ψ and ψ̇ at its end.
    Event { psi: f64, rate: f64 },
}

/// What makes the common control period cheap (see [`Model::step_fast`]): the servo's
/// exponentials at the plant steps' stage offsets, computed once per run, and the stage
/// inputs at the end of the last plant step, which are those at the start of the next.
#[derive(Clone, Debug)]
pub(super) struct FastPath {
    /// Plant step h = T / substeps (s).
    pub(super) step: f64,
    /// exp(−k·h/2 / τ) for k = 0 ..= 2·substeps (the servo's lag at every stage time).
    pub(super) exps: Vec<f64>,
    /// The first three of `exps` (one plant step's stages; all of them at one step per
    /// period) with their lag terms ([`Lag::of`] with the servo's τ, as `exps`), in place:
    /// no bounds check, no pointer to follow and no division per stage.
    pub(super) exps3: [Lag; 3],
    /// Stage inputs at the end of the last plant step, and that instant (s; NaN if the
    /// step was not taken by the fast path, so that nothing matches it).
    pub(super) end: StageInputs,
    pub(super) end_time: f64,
    /// The model's schedule, if it is valid for the model as it is now.
    pub(super) schedule: Option<std::sync::Arc<Schedule>>,
    /// Off only in tests that compare the fast path with the general step.
    pub(super) enabled: bool,
    /// The forearm joint and the time-only inputs at the start of a slipping step the fast
    /// path hands to the general step (set just before the call, taken by it): its start
    /// inputs from these instead of from the plan, the servo and the environment again.
    pub(super) handover: Option<(JointState, TimeInputs)>,
    /// A zero of ψ̇ taken by Taylor's formula from the first trial ([`Model::taylor_to_root`]);
    /// off only in a test that compares it with a further trial.
    pub(super) root_by_taylor: bool,
    /// The last sin/cos of the body tilt taken from the tilt anchor (see [`TiltCache`]).
    pub(super) tilt: TiltCache,
    /// No bias, noise, quantisation or latency: the sensor gives δ itself.
    pub(super) ideal_sensor: bool,
    /// 1/T (1/s) and the gain T/(T_f + T) of the rate filter on δ's difference quotient.
    pub(super) inv_period: f64,
    pub(super) rate_gain: f64,
    /// The slip's damping, viscous friction + swing damping (N·m·s/rad).
    pub(super) damping: f64,
    /// The general plant step runs its AVX2 + FMA build: true only where the CPU has both
    /// (a test runs the portable build on such a CPU to compare the two).
    pub(super) fma: bool,
}

impl FastPath {
    pub(super) fn new(m: &Model) -> Self {
        let n = m.substeps.max(1);
        let step = m.control_period / n as f64;
        let tau = m.servo.time_constant;
        let exps = (0..=2 * n)
            .map(|k| {
                if tau > 0.0 {
                    (-(k as f64 * 0.5 * step) / tau).exp()
                } else {
                    0.0
                }
            })
            .collect::<Vec<f64>>();
        let exps3 = [0, 1, 2].map(|k| Lag::of(exps[k], tau));
        let t = m.control_period;
        FastPath {
            step,
            exps,
            exps3,
            end: StageInputs::default(),
            end_time: f64::NAN,
            schedule: m.valid_schedule(),
            enabled: true,
            handover: None,
            root_by_taylor: true,
            tilt: TiltCache::EMPTY,
            ideal_sensor: m.sensor.is_ideal(),
            inv_period: 1.0 / t,
            rate_gain: t / (m.sensor.rate_filter_time + t),
            damping: m.friction.viscous + m.damping,
            fma: fused_multiply_add(),
        }
    }
}

/// `seg` at `u` with `fast.exps[k]`, from the copy in place (with its lag terms) at one
/// plant step per period (`N` = 1).
#[inline(always)]
pub(super) fn seg_at<const N: usize>(
    fast: &FastPath,
    seg: &ServoSegment,
    u: f64,
    k: usize,
) -> JointState {
    if N == 1 {
        seg.at_lag(u, &fast.exps3[k])
    } else {
        seg.at_exp(u, fast.exps[k])
    }
}

/// sin and cos of the body tilt φ as the tilt anchor gave them, with the anchor's origin:
/// the control instant's observation, the next plant step's start and a sticking step's
/// end are often the same φ about the same anchor, and then the same bits (an anchor is
/// only ever set from libm, so one origin means one anchor).
#[derive(Clone, Copy, Debug)]
pub(super) struct TiltCache {
    pub(super) tilt: f64,
    pub(super) origin: f64,
    pub(super) sin: f64,
    pub(super) cos: f64,
}

impl TiltCache {
    pub(super) const EMPTY: TiltCache = TiltCache {
        tilt: f64::NAN,
        origin: f64::NAN,
        sin: f64::NAN,
        cos: f64::NAN,
    };

    /// sin φ, cos φ about `anchor` if the cache holds them.
    #[inline(always)]
    pub(super) fn holds(&self, anchor: &Anchor, phi: f64) -> Option<(f64, f64)> {
        (self.tilt == phi && self.origin == anchor.origin()).then_some((self.sin, self.cos))
    }

    /// sin φ, cos φ about `anchor`, from the cache if it holds them.
    #[inline(always)]
    pub(super) fn get(&self, anchor: &Anchor, phi: f64) -> (f64, f64) {
        self.holds(anchor, phi).unwrap_or_else(|| anchor.at(phi))
    }

    #[inline(always)]
    pub(super) fn set(&mut self, anchor: &Anchor, phi: f64, (sin, cos): (f64, f64)) {
        *self = TiltCache {
            tilt: phi,
            origin: anchor.origin(),
            sin,
            cos,
        };
    }
}

/// Largest tilt change |Δ| (rad) within a plant step for the short series of
/// [`Rotated::rhs`]: sin Δ to Δ³ and cos Δ to Δ⁴ err by Δ⁵/120 < 9e-18 and Δ⁶/720 < 2e-21
/// here. Steps that turn the body further take the general step.
pub(super) const ROTATED_REACH: f64 = 1e-3;
/// ROTATED_REACH², compared with the Δ² each stage has anyway.
pub(super) const ROTATED_REACH_SQUARED: f64 = ROTATED_REACH * ROTATED_REACH;

/// One stage of the fast slip step (see [`Model::rotated`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct Rotated {
    pub(super) cos_part: f64,
    pub(super) sin_part: f64,
    /// θ1 at the stage − θ1 at the step start (rad).
    pub(super) pitch_offset: f64,
    pub(super) momentum: f64,
    pub(super) inv_inertia: f64,
    pub(super) forearm_rate: f64,
    /// dir · kinetic friction torque (N·m).
    pub(super) kinetic: f64,
}

impl Rotated {
    /// (ψ̇, L̇, Δ²) at ψ = ψ0 + `dpsi` and momentum `l`; `damping` = viscous + swing damping.
    #[inline(always)]
    pub(super) fn rhs(&self, dpsi: f64, l: f64, damping: f64) -> (f64, f64, f64) {
        let delta = dpsi + self.pitch_offset;
        let d2 = delta * delta;
        const S3: f64 = 1.0 / 6.0;
        const C4: f64 = 1.0 / 24.0;
        let sd = (-d2 * S3).mul_add(delta, delta);
        let cd = (-d2).mul_add(d2.mul_add(-C4, 0.5), 1.0);
        let (psidot, ldot) = self.rates(l, damping, sd, cd);
        (psidot, ldot, d2)
    }

    /// (ψ̇, L̇) from momentum `l` and the series' sin Δ, cos Δ.
    #[inline(always)]
    fn rates(&self, l: f64, damping: f64, sin_delta: f64, cos_delta: f64) -> (f64, f64) {
        let psidot = (l - self.momentum).mul_add(self.inv_inertia, -self.forearm_rate);
        let ldot = (-damping).mul_add(
            psidot,
            cos_delta.mul_add(
                self.cos_part,
                sin_delta.mul_add(self.sin_part, -self.kinetic),
            ),
        );
        (psidot, ldot)
    }

    /// [`Rotated::rhs`] at the step's start (ψ − ψ0 = 0, and θ1 at the start, this stage's
    /// own: `pitch_offset` is θ1 − θ1, +0 for a finite θ1): Δ = +0, so the series' sin Δ is
    /// +0, cos Δ is 1 and Δ² is 0, and the torque takes the same operations on the same
    /// operands as in `rhs` (a non-finite θ1 makes the tilt, and so both parts, NaN).
    #[inline(always)]
    pub(super) fn rhs_at_start(&self, l: f64, damping: f64) -> (f64, f64) {
        self.rates(l, damping, 0.0, 1.0)
    }
}

impl Model {
    /// A slip stage's inputs with the gravity and wind torque written for the tilt
    /// φ0 + Δ about the step start's tilt φ0 (sin φ0 = `s0`, cos φ0 = `c0`). The torque of
    /// both is P·cos φ + Q·sin φ with P = −g·Σms_x + F·b_y and Q = g·Σms_y + F·b_x (the
    /// same terms as [`Model::stage_rhs`]), so by the addition theorem it is
    /// cos Δ·(P c0 + Q s0) + sin Δ·(Q c0 − P s0): per RK4 stage only sin Δ, cos Δ of a tiny Δ.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn rotated(
        &self,
        x: &StageInputs,
        wind: f64,
        kinetic: f64,
        s0: f64,
        c0: f64,
        theta0: f64,
        dir: f64,
    ) -> Rotated {
        let g = self.robot.gravity;
        let p = (-g).mul_add(x.sx, wind * x.by);
        let q = g.mul_add(x.sy, wind * x.bx);
        Rotated {
            cos_part: p.mul_add(c0, q * s0),
            sin_part: q.mul_add(c0, -(p * s0)),
            pitch_offset: x.j.forearm.angle - theta0,
            momentum: x.momentum,
            inv_inertia: x.inv_inertia,
            forearm_rate: x.j.forearm.rate,
            kinetic: dir * kinetic,
        }
    }
}

impl Model {
    /// sin φ, cos φ of the body tilt from the tilt anchor (moved to φ if it is out of reach),
    /// through the [`TiltCache`].
    #[inline(always)]
    pub(super) fn tilt_sincos(&self, d: &mut Data, phi: f64) -> (f64, f64) {
        let a = Anchor::near_or_new(&mut d.anchors[2], phi);
        if let Some(sc) = d.fast.tilt.holds(&a, phi) {
            return sc;
        }
        let sc = a.at(phi);
        d.fast.tilt.set(&a, phi, sc);
        sc
    }

    /// Stage inputs from the forearm joint and the time-only inputs.
    #[inline(always)]
    pub(super) fn stage_from(
        &self,
        d: &mut Data,
        forearm: JointState,
        x: &TimeInputs,
    ) -> StageInputs {
        let j = Self::joints_from(d, forearm, x);
        self.stage_of(j, x.wind, x.friction)
    }

    /// The joints of a stage: the forearm's with its sin/cos from the forearm anchor, the
    /// rear arm's from the time-only inputs.
    #[inline(always)]
    fn joints_from(d: &mut Data, forearm: JointState, x: &TimeInputs) -> Joints {
        let (sin1, cos1) = Anchor::near_at(&mut d.anchors[0], forearm.angle);
        Joints {
            forearm,
            rear: x.rear,
            sin1,
            cos1,
            sin5: x.sin5,
            cos5: x.cos5,
        }
    }

    /// [`Model::stage_from`] written into `d.fast.end` (where the next plant step looks for
    /// its start inputs), the time-only inputs copied there first, straight from `x` (the
    /// schedule's rows): as one struct store at the end, they were held in registers across
    /// the stage's arithmetic and spilled. The same operations as [`Model::stage_of`] (keep
    /// the two alike; the fast path's tests against the general step compare them).
    #[inline(always)]
    pub(super) fn stage_into_end(&self, d: &mut Data, forearm: JointState, x: &TimeInputs) {
        let e = &mut d.fast.end;
        e.j.rear = x.rear;
        e.j.sin5 = x.sin5;
        e.j.cos5 = x.cos5;
        e.wind = x.wind;
        let j = Self::joints_from(d, forearm, x);
        let (inertia, momentum, sx, sy) = self.coeffs.stage_terms(&j);
        let (bx, by) = self.coeffs.box_shape_from(j.sin1, j.cos1);
        let e = &mut d.fast.end;
        e.j.forearm = forearm;
        e.j.sin1 = j.sin1;
        e.j.cos1 = j.cos1;
        e.inertia = inertia;
        e.inv_inertia = 1.0 / inertia;
        e.momentum = momentum;
        e.sx = sx;
        e.sy = sy;
        e.bx = bx;
        e.by = by + self.wind.height_above_box;
        e.kinetic = self.friction.kinetic_torque * x.friction;
        // Every field is written above: a field added to StageInputs stops this pattern
        // from compiling until it is written here too.
        let StageInputs {
            j: _,
            inertia: _,
            inv_inertia: _,
            momentum: _,
            sx: _,
            sy: _,
            bx: _,
            by: _,
            wind: _,
            kinetic: _,
        } = e;
    }

    /// One control period without a hard stop or an input jump inside it: the plant steps
    /// that stick or slip throughout are taken here, with the time-only inputs from the
    /// schedule, the servo's exponentials from a table and each step's start inputs reused
    /// from the previous step's end; a step with a friction event in it is handed to the
    /// general [`Model::plant_step`], from the same state.
    #[inline(always)]
    pub(super) fn step_fast(
        &self,
        d: &mut Data,
        sch: Option<&Schedule>,
        seg: &ServoSegment,
        t0: f64,
        t1: f64,
        common: bool,
    ) {
        // One plant step per period (the default) with the loop and its indices folded.
        if common || self.substeps == 1 {
            // The schedule's presence decided here, so that the common build of the step
            // (a schedule) carries none of the work of evaluating the inputs.
            match sch {
                Some(sc) => self.step_fast_with::<1>(d, Some(sc), seg, t0, t1),
                None => self.step_fast_with::<1>(d, None, seg, t0, t1),
            }
        } else {
            self.step_fast_with::<0>(d, sch, seg, t0, t1)
        }
    }

    /// [`Model::step_fast`] with `N` plant steps per period (0: `self.substeps`).
    #[inline(always)]
    pub(super) fn step_fast_with<const N: usize>(
        &self,
        d: &mut Data,
        sch: Option<&Schedule>,
        seg: &ServoSegment,
        t0: f64,
        t1: f64,
    ) {
        let n = if N == 0 { self.substeps } else { N };
        let h = d.fast.step;
        let eps = 1e-9 * h;
        let first = d.periods_done * n;
        for s in 0..n {
            let i = first + s;
            // The same stage times as `Model::stage_times` (the schedule's).
            let ta = if s == 0 { t0 } else { t0 + s as f64 * h };
            let tb = if s + 1 == n {
                t1
            } else {
                t0 + (s + 1) as f64 * h
            };
            let tm = ta + 0.5 * (tb - ta);
            let span: Span = (ta + eps, tb - eps);
            let ua = s as f64 * h;
            // The period's end exactly as `step` computes it, so the next period's start
            // matches this step's end bit for bit.
            let ub = if s + 1 == n {
                self.control_period
            } else {
                (s + 1) as f64 * h
            };
            let outcome = match d.contact {
                Contact::Stick => {
                    let f1 = seg_at::<N>(&d.fast, seg, ub, 2 * s + 2);
                    let x1 = self.time_inputs(d, sch, i, 2, tb, span);
                    if self.stick_step_fast(d, f1, &x1, tb) {
                        FastSlip::Taken
                    } else {
                        FastSlip::General
                    }
                }
                Contact::Slip(dir) => {
                    let f = [
                        seg_at::<N>(&d.fast, seg, ua, 2 * s),
                        seg_at::<N>(&d.fast, seg, 0.5 * (ua + ub), 2 * s + 1),
                        seg_at::<N>(&d.fast, seg, ub, 2 * s + 2),
                    ];
                    let x = match sch {
                        Some(sc) => sc.step_at(i),
                        None => StepInputs::Evaluated([
                            self.time_inputs(d, sch, i, 0, ta, span),
                            self.time_inputs(d, sch, i, 1, tm, span),
                            self.time_inputs(d, sch, i, 2, tb, span),
                        ]),
                    };
                    self.slip_step_fast(d, &f, &x, (ta, tb), dir as f64)
                }
            };
            match outcome {
                FastSlip::Taken => {}
                FastSlip::General => self.plant_step(d, seg, ta, tb - ta, None),
                FastSlip::Event { psi, rate } => {
                    self.plant_step(d, seg, ta, tb - ta, Some((psi, rate)))
                }
            }
        }
    }

    /// A plant step ending at `tb` that sticks throughout, if it does (else nothing changes).
    #[inline(always)]
    pub(super) fn stick_step_fast(
        &self,
        d: &mut Data,
        f1: JointState,
        x: &TimeInputs,
        tb: f64,
    ) -> bool {
        // Written in place (see `slip_step_fast`).
        self.stage_into_end(d, f1, x);
        // The tilt's sin/cos after the stage inputs (the two use different anchors), so
        // that they are made where they are used.
        let psi = d.forearm_angle;
        let phi = psi + f1.angle;
        let (s, c) = self.tilt_sincos(d, phi);
        let x1 = &d.fast.end;
        let gravity = self.coeffs.gravity_of(x1.sx, x1.sy, s, c);
        let wind = SwingCoefficients::wind_of(x1.bx, x1.by, s, c, x1.wind);
        let need = self.coeffs.forearm_frame_momentum_rate(&x1.j, x1.inertia) - (gravity + wind);
        if need.abs() > self.friction.static_torque * x.friction {
            return false;
        }
        d.counters.plant_steps += 1;
        d.counters.stick_steps += 1;
        d.momentum = x1.momentum + x1.inertia * f1.rate;
        d.friction_torque = need;
        d.slip_rate = 0.0;
        d.fast.end_time = tb;
        true
    }

    /// A plant step over (ta, tb) that slips in direction `dir` throughout, if it does;
    /// `f` and `x`: the forearm joint and the time-only inputs at its start, middle, end.
    #[inline(always)]
    pub(super) fn slip_step_fast(
        &self,
        d: &mut Data,
        f: &[JointState; 3],
        x: &StepInputs,
        (ta, tb): (f64, f64),
        dir: f64,
    ) -> FastSlip {
        // The last step ended here with the joints where they are now: its end inputs are
        // this step's start inputs (used in place), but for the wind and friction level,
        // which are read inside each step's own span (they may jump at a step edge).
        let e = &d.fast.end;
        let reuse = d.fast.end_time == ta
            && e.j.forearm.angle == f[0].angle
            && e.j.forearm.rate == f[0].rate;
        if !reuse {
            self.stage_into_end(d, f[0], &x.stage(0));
        }
        let (psi, l) = (d.forearm_angle, d.momentum);
        let x0 = &d.fast.end;
        let v0 = x0.slip_rate_at(l);
        if v0 * dir < -SLIP_RATE_EPS {
            d.fast.handover = Some((f[0], x.stage(0)));
            return FastSlip::General;
        }
        let dt = tb - ta;
        // The tilt at the step start, exactly (series about a libm anchor); within the step
        // it moves by Δ = (ψ − ψ0) + (θ1 − θ1(t0)), a few µrad to mrad.
        let theta0 = d.fast.end.j.forearm.angle;
        let phi0 = psi + theta0;
        let (s0, c0) = self.tilt_sincos(d, phi0);
        let damping = d.fast.damping;
        let kinetic0 = self.friction.kinetic_torque * x.stage(0).friction;
        // RK4 on (ψ − ψ0, L), each stage as soon as its inputs are made (fewer values live
        // at once; the same operations).
        let hdt = 0.5 * dt;
        let g0 = self.rotated(&d.fast.end, x.stage(0).wind, kinetic0, s0, c0, theta0, dir);
        let (k1p, k1l) = g0.rhs_at_start(l, damping);
        let xm = self.stage_from(d, f[1], &x.stage(1));
        let gm = self.rotated(&xm, xm.wind, xm.kinetic, s0, c0, theta0, dir);
        let (k2p, k2l, r2) = gm.rhs(hdt * k1p, k1l.mul_add(hdt, l), damping);
        let (k3p, k3l, r3) = gm.rhs(hdt * k2p, k2l.mul_add(hdt, l), damping);
        // The end inputs go straight where the next step looks for its start inputs (no
        // copy through the stack): a step not taken here goes to the general step, which
        // marks them stale.
        self.stage_into_end(d, f[2], &x.stage(2));
        let x1 = &d.fast.end;
        let g1 = self.rotated(x1, x1.wind, x1.kinetic, s0, c0, theta0, dir);
        let (k4p, k4l, r4) = g1.rhs(dt * k3p, k3l.mul_add(dt, l), damping);
        // (f64::max ignores a NaN: this is "any of them at least the reach".)
        if r2.max(r3).max(r4) >= ROTATED_REACH_SQUARED {
            // The tilt moved too far in one step for the short series: the general step.
            d.fast.handover = Some((f[0], x.stage(0)));
            return FastSlip::General;
        }
        let psi1 = (dt / 6.0).mul_add(2.0f64.mul_add(k2p + k3p, k1p + k4p), psi);
        let l1 = (dt / 6.0).mul_add(2.0f64.mul_add(k2l + k3l, k1l + k4l), l);
        let v1 = x1.slip_rate_at(l1);
        if v1 * dir <= 0.0 {
            // ψ̇ reaches zero inside the step: the general step locates it, starting from
            // this whole-step result instead of integrating the step again.
            d.fast.handover = Some((f[0], x.stage(0)));
            return FastSlip::Event {
                psi: psi1,
                rate: v1,
            };
        }
        d.counters.plant_steps += 1;
        d.forearm_angle = psi1;
        d.momentum = l1;
        d.slip_rate = v1;
        d.friction_torque = -dir * x1.kinetic - self.friction.viscous * v1;
        d.fast.end_time = tb;
        FastSlip::Taken
    }
}

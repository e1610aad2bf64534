//! What the plant shows at a control instant: the true observation, and the measurement
//! through the angle sensor and the upper computer's δ = l8·sin β.

use super::*;

impl Model {
    /// The plant's true state now.
    pub fn observe(&self, d: &Data) -> Observation {
        self.observe_inner(d).0
    }

    /// The observation, the planned rear-arm motion and l8 (m).
    #[inline]
    pub(super) fn observe_inner(&self, d: &Data) -> (Observation, (f64, f64), f64) {
        let core = self.observe_core(d);
        (self.observation(d, &core), core.rear, core.line_to_box)
    }

    /// The full observation from its core.
    #[inline]
    pub(super) fn observation(&self, d: &Data, core: &Core) -> Observation {
        Observation {
            time: d.time,
            body_offset: core.body_offset,
            swing_angle: (core.body_offset / core.line_to_box).asin(),
            body_tilt: core.body_tilt,
            forearm_pitch: d.forearm_pitch,
            forearm_rate: d.forearm_rate,
            rear_pitch: core.rear.0,
            slip_rate: d.slip_rate,
            contact: d.contact,
            friction_torque: d.friction_torque,
            wind_force: self.wind.force(d.time),
        }
    }

    /// δ, l8, φ and the rear arm now: what every control instant needs.
    #[inline(always)]
    pub(super) fn observe_core(&self, d: &Data) -> Core {
        // The last plant step's end is now: its joints (and their sin/cos) are known.
        let e = &d.fast.end;
        let (rear, s1, c1) = match d.fast.end_time == d.time && e.j.forearm.angle == d.forearm_pitch
        {
            true => ((e.j.rear.angle, e.j.rear.rate), e.j.sin1, e.j.cos1),
            false => {
                let mut hint = d.plan_hint;
                let rear = self.rear_plan.eval(d.time, &mut hint);
                let (s1, c1) = d.anchors[0].at(d.forearm_pitch);
                ((rear.angle, rear.rate), s1, c1)
            }
        };
        let phi = d.forearm_angle + d.forearm_pitch;
        let (s, c) = d.fast.tilt.get(&d.anchors[2], phi);
        let (bx, by) = self.coeffs.box_shape_from(s1, c1);
        Core {
            body_offset: SwingCoefficients::offset_of(bx, by, s, c),
            line_to_box: self.coeffs.line_to_box(s1, c1),
            // The box's depth below the line, l8·cos β: the other coordinate of the same point.
            box_depth: c.mul_add(by, s * bx).abs(),
            body_tilt: phi,
            tilt_sincos: (s, c),
            rear,
        }
    }

    /// What the controller sees now: β through the angle sensor, δ = l8·sin β computed by
    /// the upper computer, dδ/dt by a filtered difference. Advances the sensor's state
    /// (noise, delay line, filter), so call it once per control period.
    pub fn measure(&self, d: &mut Data) -> Measurement {
        self.measure_observe(d).0
    }

    /// [`Model::measure`] together with the [`Model::observe`] it is based on.
    pub fn measure_observe(&self, d: &mut Data) -> (Measurement, Observation) {
        let core = self.observe_core(d);
        let m = self.measure_core(d, &core);
        (m, self.observation(d, &core))
    }

    /// The measurement from the observation's core (see [`Model::measure`]).
    #[inline(always)]
    pub(super) fn measure_core(&self, d: &mut Data, core: &Core) -> Measurement {
        self.measure_core_known(d, core, SensorKnown::Unknown)
    }

    /// [`Model::measure_core`]; `known`: what the caller knows of the sensor for the whole
    /// run (the rest `d` and the model say).
    #[inline(always)]
    pub(super) fn measure_core_known(
        &self,
        d: &mut Data,
        core: &Core,
        known: SensorKnown,
    ) -> Measurement {
        // The next plant step starts at this tilt.
        let a = d.anchors[2];
        d.fast.tilt.set(&a, core.body_tilt, core.tilt_sincos);
        let sn = &self.sensor;
        let ideal = match known {
            SensorKnown::Ideal => true,
            SensorKnown::NoiseAndBias => false,
            SensorKnown::Unknown => d.fast.ideal_sensor,
        };
        // δ = l8·sin β as the upper computer computes it (an ideal sensor gives δ itself).
        let offset = if ideal {
            core.body_offset
        } else if known == SensorKnown::NoiseAndBias
            || (sn.quantisation == 0.0 && sn.latency_periods == 0)
        {
            // Noise and bias only: β + ε with ε small, and l8·sin(β + ε) by the addition
            // theorem (l8·sin β = δ, l8·cos β = the box's depth, both coordinates of the box
            // centre) — the same number as asin then sin, without the two libm calls or a
            // square root; a large ε (> 0.01 rad) takes them.
            let mut eps = sn.bias;
            if known == SensorKnown::NoiseAndBias || sn.noise_std > 0.0 {
                let n: f64 = StandardNormal.sample(&mut d.rng);
                eps += sn.noise_std * n;
            }
            let (delta, l8) = (core.body_offset, core.line_to_box);
            if eps.abs() < 0.01 {
                let e2 = eps * eps;
                const S3: f64 = 1.0 / 6.0;
                const S5: f64 = 1.0 / 20.0;
                const S7: f64 = 1.0 / 42.0;
                const C4: f64 = 1.0 / 12.0;
                const C6: f64 = 1.0 / 30.0;
                const C8: f64 = 1.0 / 56.0;
                let se = eps * (1.0 - e2 * S3 * (1.0 - e2 * S5 * (1.0 - e2 * S7)));
                let ce = 1.0 - 0.5 * e2 * (1.0 - e2 * C4 * (1.0 - e2 * C6 * (1.0 - e2 * C8)));
                delta.mul_add(ce, core.box_depth * se)
            } else {
                l8 * ((delta / l8).asin() + eps).sin()
            }
        } else {
            let mut beta = (core.body_offset / core.line_to_box).asin() + sn.bias;
            if sn.noise_std > 0.0 {
                let n: f64 = StandardNormal.sample(&mut d.rng);
                beta += sn.noise_std * n;
            }
            if sn.quantisation > 0.0 {
                beta = sn.quantisation * (beta / sn.quantisation).round();
            }
            let len = d.delay.len();
            if d.periods_done == 0 {
                d.delay.iter_mut().for_each(|x| *x = beta);
            }
            d.delay[d.delay_head] = beta;
            d.delay_head += 1;
            if d.delay_head == len {
                d.delay_head = 0;
            }
            core.line_to_box * d.delay[d.delay_head].sin()
        };
        let rate = match d.prev_offset {
            None => 0.0,
            Some(p) => {
                let raw = (offset - p) * d.fast.inv_period;
                d.rate_estimate + d.fast.rate_gain * (raw - d.rate_estimate)
            }
        };
        d.rate_estimate = rate;
        d.prev_offset = Some(offset);
        Measurement {
            time: d.time,
            dt: self.control_period,
            body_offset: offset,
            body_offset_rate: rate,
            forearm_pitch: d.forearm_pitch,
            rear_pitch: Some(core.rear),
        }
    }
}

/// What a run loop knows of its sensor for the whole run, so that its copy of the
/// measurement tests nothing of it per period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum SensorKnown {
    /// No bias, noise, quantisation or latency.
    Ideal,
    /// With noise (and any bias), without quantisation or latency.
    NoiseAndBias,
    /// The model says.
    Unknown,
}

/// The part of an observation every control instant needs.
#[derive(Clone, Copy, Debug)]
pub(super) struct Core {
    pub(super) body_offset: f64,
    /// l8 (m).
    pub(super) line_to_box: f64,
    /// |l8·cos β| (m): the box centre's distance below (or above) the line.
    pub(super) box_depth: f64,
    pub(super) body_tilt: f64,
    /// sin φ, cos φ as the tilt anchor gives them.
    pub(super) tilt_sincos: (f64, f64),
    /// θ5 (rad) and θ̇5 (rad/s) as planned.
    pub(super) rear: (f64, f64),
}

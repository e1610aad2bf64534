//! `antisway-analysis`: linear analysis of the anti-swing loop — what a control engineer asks
//! before trusting a controller on the line: is the loop stable, with what margins, and how
//! much swing damping does it rely on?
//!
//! The pieces, in the order a loop meets them:
//! - the plant, linearised by the simulator ([`antisway_sim::linear`]) in either contact
//!   regime, sampled exactly with a zero-order hold at the control period ([`Discrete::zoh`]:
//!   the command ω is held over a period, as the simulator holds it);
//! - the angle sensor's latency, a delay of whole periods;
//! - the controller: the discrete PID law of `antisway_control::pid` without its limits
//!   ([`pid_law`]), including the derivative filter and, for `rate_source = "measured"`, the
//!   sensing chain's rate filter; with the extended state observer of the feedforward fuzzy
//!   PID and of ADRC ([`DisturbanceObserver`]) when the controller has one.
//!
//! From them: the loop transfer function L(z) = −K(z)·z⁻ᵈ·P(z) on the unit circle (the
//! sampled loop's exact frequency response, no continuous approximation), its gain, phase,
//! modulus and delay margins ([`Margins`]), and the closed loop's poles ([`Pole`]), which
//! decide stability without the caveats of margins.
//!
//! Why a crate of its own: it needs linear algebra (nalgebra: matrix exponential, complex
//! eigenvalues) that neither the simulator nor the `no_std` controllers should carry. No I/O.

use antisway_control::{PidGains, PidSettings, RateSource};
use antisway_sim::linear::{LinearPlant, Regime};
use antisway_sim::Model;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use serde::Serialize;

/// What cannot be analysed, and why (the message names the input to change).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
}

fn invalid(field: &str, message: impl Into<String>) -> AnalysisError {
    AnalysisError::Invalid {
        field: field.to_string(),
        message: message.into(),
    }
}

/// Largest |entry| of A·T, B·T the sampled plant is built from (see [`Discrete::zoh`]).
pub const MAX_RATE_PER_PERIOD: f64 = 1e8;

/// Longest sensor delay (control periods) a [`Loop`] holds: 0.2 s at 1 kHz.
pub const MAX_DELAY_PERIODS: usize = 200;

/// The eigenvalues of `m`, NaN if its Schur form does not converge (nalgebra's own
/// `complex_eigenvalues` iterates without a bound on a matrix of rounding noise).
fn eigenvalues(m: &DMatrix<f64>) -> Vec<Complex64> {
    match m.clone().try_schur(f64::EPSILON, 100 * m.nrows().max(10)) {
        Some(schur) => schur.complex_eigenvalues().iter().copied().collect(),
        None => vec![Complex64::new(f64::NAN, f64::NAN); m.nrows()],
    }
}

/// A single-input single-output discrete system x⁺ = A x + B u, y = C x + D u.
#[derive(Clone, Debug)]
pub struct Discrete {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: DVector<f64>,
    pub d: f64,
    /// Sample period (s).
    pub period: f64,
}

impl Discrete {
    /// The plant sampled with the command held over each period: A_d = e^{AT},
    /// B_d = ∫₀ᵀ e^{As} ds B, both from the exponential of [[A, B], [0, 0]]·T.
    pub fn zoh(plant: &LinearPlant, period: f64) -> Result<Self, AnalysisError> {
        if !(period.is_finite() && period > 0.0) {
            return Err(invalid(
                "period",
                "the control period must be a positive number of seconds",
            ));
        }
        let n = plant.b.len();
        let mut m = DMatrix::zeros(n + 1, n + 1);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = plant.a[i][j] * period;
            }
            m[(i, n)] = plant.b[i] * period;
        }
        if !m.iter().all(|v| v.is_finite()) {
            return Err(invalid(
                "plant",
                "the linear plant has non-finite coefficients",
            ));
        }
        // A rate of 1e8 per period is a time constant of 1e-8 periods: no swing, joint or
        // sensor is that fast, and e^{AT} of such a matrix is all rounding.
        if m.amax() > MAX_RATE_PER_PERIOD {
            return Err(invalid(
                "plant",
                format!(
                    "the linear plant's rates reach {:.3e} per control period (at most {MAX_RATE_PER_PERIOD:.0e}): a parameter such as swing.damping, a friction or an inertia is far outside physical values",
                    m.amax()
                ),
            ));
        }
        let e = m.exp();
        if !e.iter().all(|v| v.is_finite()) {
            return Err(invalid(
                "plant",
                "the sampled plant e^{AT} is not finite: a parameter is far outside physical values",
            ));
        }
        Ok(Discrete {
            a: e.view((0, 0), (n, n)).into_owned(),
            b: e.view((0, n), (n, 1)).column(0).into_owned(),
            c: DVector::from_column_slice(&plant.c),
            d: 0.0,
            period,
        })
    }

    /// The system whose one step is `step(state, input) → (next state, output)`, which
    /// must be linear: its matrices are read off by stepping unit vectors.
    fn from_linear_step(
        n: usize,
        period: f64,
        step: impl Fn(&[f64], f64) -> (Vec<f64>, f64),
    ) -> Self {
        let mut a = DMatrix::zeros(n, n);
        let mut c = DVector::zeros(n);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let (next, y) = step(&e, 0.0);
            for i in 0..n {
                a[(i, k)] = next[i];
            }
            c[k] = y;
        }
        let (next, d) = step(&vec![0.0; n], 1.0);
        Discrete {
            a,
            b: DVector::from_vec(next),
            c,
            d,
            period,
        }
    }

    /// The transfer function C (zI − A)⁻¹ B + D at `z`.
    pub fn at(&self, z: Complex64) -> Complex64 {
        let n = self.b.len();
        if n == 0 {
            return Complex64::new(self.d, 0.0);
        }
        let m = DMatrix::from_fn(n, n, |i, j| {
            let diag = if i == j { z } else { Complex64::new(0.0, 0.0) };
            diag - Complex64::new(self.a[(i, j)], 0.0)
        });
        let b = DVector::from_fn(n, |i, _| Complex64::new(self.b[i], 0.0));
        match m.lu().solve(&b) {
            Some(v) => (0..n).map(|i| v[i] * self.c[i]).sum::<Complex64>() + self.d,
            // z is a pole: the response is unbounded there.
            None => Complex64::new(f64::INFINITY, 0.0),
        }
    }
}

/// The controller analysed: the PID law (fixed gains, or a gain-scheduled controller's
/// gains frozen at one point of its schedule), the sensing chain's rate filter and, for the
/// feedforward fuzzy PID and ADRC, their disturbance observer (ADRC: zero PID gains and the
/// observer's law on its estimate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearPid {
    pub gains: PidGains,
    pub settings: PidSettings,
    /// The sensing chain's filter on δ's difference quotient (s), used by
    /// `rate_source = "measured"` (`[sensor] rate_filter_time`).
    pub sensor_rate_filter_time: f64,
    /// The feedforward fuzzy PID's or ADRC's extended state observer (see
    /// [`DisturbanceObserver`]).
    pub observer: Option<DisturbanceObserver>,
}

/// The extended state observer on δ̇ = b0·ω + f of `antisway_control::feedforward` and
/// `antisway_control::adrc` (poles at −ω_o, forward Euler): its −f̂/b0 is added to ω, and
/// ADRC's −ω_c·δ̂/b0 too.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisturbanceObserver {
    /// ω_o (rad/s).
    pub bandwidth: f64,
    /// b0 (m/rad).
    pub input_gain: f64,
    /// ω_c (rad/s) of ADRC's law on the estimated offset; 0 for the feedforward controller.
    pub estimate_feedback: f64,
}

/// The PID law of `antisway_control::pid` as a linear system from the measured δ (m,
/// deviation from the operating point) to ω (rad/s): its state is δ at the last sample, the
/// sensor's rate estimate (measured rate only) and the filtered error rate (if Kd ≠ 0), then
/// the integral (if Ki ≠ 0).
/// The limits and anti-windup are left out (they act only on large signals), as is the
/// bumpless start (it sets the initial state, not the dynamics).
pub fn pid_law(pid: &LinearPid, period: f64) -> Result<Discrete, AnalysisError> {
    let s = pid.settings;
    let g = pid.gains;
    if !(g.kp.is_finite() && g.ki.is_finite() && g.kd.is_finite()) {
        return Err(invalid("pid.kp/ki/kd", "gains must be finite numbers"));
    }
    if let Some(o) = pid.observer {
        let ok = o.bandwidth.is_finite()
            && o.bandwidth > 0.0
            && o.input_gain.is_finite()
            && o.input_gain != 0.0
            && o.estimate_feedback.is_finite();
        if !ok {
            return Err(invalid(
                "observer_bandwidth/input_gain",
                "the observer needs ω_o > 0, a finite, non-zero b0 and a finite ω_c",
            ));
        }
    }
    let a = period / (s.derivative_filter_time + period);
    let rate_gain = period / (pid.sensor_rate_filter_time.max(0.0) + period);
    let k_out = s.speed_scale * s.direction;
    let measured = s.rate_source == RateSource::Measured;
    // A zero gain's states would be poles at z = 1 (an integral that never moves) or at the
    // filters' own poles, touched by nothing: they are left out.
    let with_rate = g.kd != 0.0;
    let with_integral = g.ki != 0.0;
    let rate_states = match (with_rate, measured) {
        (false, _) => 0,
        (true, false) => 2,
        (true, true) => 3,
    };
    let observer = pid.observer;
    let pid_states = rate_states + usize::from(with_integral);
    let n = pid_states + if observer.is_some() { 3 } else { 0 };
    // State: [δ_prev, (r,) ė_f] if Kd ≠ 0, then [I] if Ki ≠ 0, then the observer's
    // [δ̂, f̂, ω of the last sample].
    let step = move |x: &[f64], delta: f64| -> (Vec<f64>, f64) {
        let error = -s.offset_scale * delta;
        let mut next = Vec::with_capacity(n);
        let rate = if with_rate {
            let prev = x[0];
            if measured {
                let raw = (delta - prev) / period;
                let r = x[1] + rate_gain * (raw - x[1]);
                let rate = (1.0 - a) * x[2] - a * s.offset_scale * r;
                next.extend_from_slice(&[delta, r, rate]);
                rate
            } else {
                let raw = -s.offset_scale * (delta - prev) / period;
                let rate = (1.0 - a) * x[1] + a * raw;
                next.extend_from_slice(&[delta, rate]);
                rate
            }
        } else {
            0.0
        };
        let integral = if with_integral { x[rate_states] } else { 0.0 };
        let u = g.kp * error + g.kd * rate + integral;
        if with_integral {
            next.push(integral + g.ki * error * period);
        }
        let Some(o) = observer else {
            return (next, k_out * u);
        };
        // The observer first (as the controller updates it before the PID), with the
        // command of the last sample; its −f̂/b0 is added inside the limits.
        let (z1, z2, last) = (x[pid_states], x[pid_states + 1], x[pid_states + 2]);
        let (wo, b0) = (o.bandwidth, o.input_gain);
        let err = delta - z1;
        let z1 = z1 + period * (z2 + b0 * last + 2.0 * wo * err);
        let z2 = z2 + period * wo * wo * err;
        let w = k_out * u - (o.estimate_feedback * z1 + z2) / b0;
        next.extend_from_slice(&[z1, z2, w]);
        (next, w)
    };
    Ok(Discrete::from_linear_step(n, period, step))
}

/// The loop closed: the plant sampled, the sensor's delay and the controller.
#[derive(Clone, Debug)]
pub struct Loop {
    pub plant: Discrete,
    pub controller: Discrete,
    /// The angle sensor's latency in whole periods.
    pub delay: usize,
}

impl Loop {
    pub fn new(
        plant: &LinearPlant,
        pid: &LinearPid,
        period: f64,
        delay: usize,
    ) -> Result<Self, AnalysisError> {
        if delay > MAX_DELAY_PERIODS {
            return Err(invalid(
                "sensor.latency",
                format!(
                    "{delay} control periods of latency; the linear analysis holds at most {MAX_DELAY_PERIODS} (each is a state of the loop, and its eigenvalues cost the cube of their number); simulate longer latencies"
                ),
            ));
        }
        let l = Loop {
            plant: Discrete::zoh(plant, period)?,
            controller: pid_law(pid, period)?,
            delay,
        };
        // Finite gains can still overflow in the loop's products (kp = 1e308 times the
        // plant's coefficients): its poles would then be NaN, which no verdict may read.
        if l.closed_loop_matrix().iter().any(|x| !x.is_finite()) {
            return Err(invalid(
                "controller gains",
                format!(
                    "kp = {:e}, ki = {:e}, kd = {:e} overflow f64 in the closed loop's matrix (times the plant's coefficients); give gains a few orders of magnitude smaller",
                    pid.gains.kp, pid.gains.ki, pid.gains.kd
                ),
            ));
        }
        Ok(l)
    }

    fn period(&self) -> f64 {
        self.plant.period
    }

    /// L(z) = −K(z)·z⁻ᵈ·P(z) at `hz`: broken at the command, negative feedback, so the
    /// closed loop is stable when the Nyquist plot of L keeps −1 on its left.
    pub fn loop_at_hz(&self, hz: f64) -> Complex64 {
        self.parts_at_hz(hz).2
    }

    /// P, K and L at `hz` (z = e^{j2πfT}).
    pub fn parts_at_hz(&self, hz: f64) -> (Complex64, Complex64, Complex64) {
        let z = Complex64::from_polar(1.0, core::f64::consts::TAU * hz * self.period());
        let (p, k) = (self.plant.at(z), self.controller.at(z));
        (p, k, -k * z.powi(-(self.delay as i32)) * p)
    }

    /// One period of the closed loop from state `x` with white noise `noise` (m) on the
    /// measured δ: the next state, and (δ, ω) now.
    fn closed_step(&self, x: &[f64], noise: f64) -> (Vec<f64>, f64, f64) {
        let (np, nd, nc) = (self.plant.b.len(), self.delay, self.controller.b.len());
        let (xp, rest) = x.split_at(np);
        let (line, xc) = rest.split_at(nd);
        let y: f64 = (0..np).map(|i| self.plant.c[i] * xp[i]).sum();
        // The measurement: δ now, or d periods ago from the delay line (the noise is white,
        // so where in the line it enters does not change its effect's statistics).
        let measured = if nd == 0 { y } else { line[nd - 1] } + noise;
        let w: f64 = (0..nc).map(|i| self.controller.c[i] * xc[i]).sum::<f64>()
            + self.controller.d * measured;
        let mut next = Vec::with_capacity(x.len());
        for i in 0..np {
            next.push(
                (0..np).map(|j| self.plant.a[(i, j)] * xp[j]).sum::<f64>() + self.plant.b[i] * w,
            );
        }
        if nd > 0 {
            next.push(y);
            next.extend_from_slice(&line[..nd - 1]);
        }
        for i in 0..nc {
            next.push(
                (0..nc)
                    .map(|j| self.controller.a[(i, j)] * xc[j])
                    .sum::<f64>()
                    + self.controller.b[i] * measured,
            );
        }
        (next, y, w)
    }

    fn state_len(&self) -> usize {
        self.plant.b.len() + self.delay + self.controller.b.len()
    }

    /// The closed loop as a system from white noise on the measured δ to δ (or, with
    /// `command`, to ω), read off [`Loop::closed_step`].
    fn closed(&self, command: bool) -> Discrete {
        Discrete::from_linear_step(self.state_len(), self.period(), |x, noise| {
            let (next, y, w) = self.closed_step(x, noise);
            (next, if command { w } else { y })
        })
    }

    /// The closed loop's matrix over the state [plant, delay line, controller]: the
    /// simulator's order within a period (measure, command, hold the command over the period).
    pub fn closed_loop_matrix(&self) -> DMatrix<f64> {
        self.closed(false).a
    }

    /// How white noise on the measured δ shows in the closed loop (see [`NoiseGains`]);
    /// `None` if the loop is unstable (the variance grows without bound).
    pub fn noise_gains(&self) -> Option<NoiseGains> {
        // δ = C_δ x; ω = C_ω x + D n.
        let (to_offset, to_command) = (self.closed(false), self.closed(true));
        let (a, b) = (to_offset.a, to_offset.b);
        // (f64::max would drop the NaN of an eigenvalue problem that did not converge.)
        let radius = eigenvalues(&a)
            .iter()
            .map(|z| z.norm())
            .fold(
                0.0,
                |r: f64, n| if n.is_nan() { f64::NAN } else { r.max(n) },
            );
        if radius.is_nan() || radius >= 1.0 - 1e-12 {
            return None;
        }
        // P = Σ_k A^k B Bᵀ (Aᵀ)^k by doubling (Smith): each pass adds as many terms as it
        // has; stop when A^(2^j) has died out.
        let mut p = &b * b.transpose();
        let mut ak = a;
        for _ in 0..64 {
            p = &p + &ak * &p * ak.transpose();
            ak = &ak * &ak;
            if ak.amax() < 1e-14 {
                break;
            }
        }
        let var = |c: &DVector<f64>| (c.transpose() * &p * c)[(0, 0)];
        let d_w = to_command.d;
        Some(NoiseGains {
            body_offset: var(&to_offset.c).max(0.0).sqrt(),
            forearm_speed: (var(&to_command.c) + d_w * d_w).max(0.0).sqrt(),
        })
    }

    /// The closed loop's poles.
    pub fn poles(&self) -> Vec<Pole> {
        let m = self.closed_loop_matrix();
        let mut poles: Vec<Pole> = eigenvalues(&m)
            .iter()
            .map(|&z| Pole::from_z(z, self.period()))
            .collect();
        poles.sort_by(|a, b| b.magnitude.total_cmp(&a.magnitude));
        poles
    }
}

/// Steady-state standard deviations per unit standard deviation of white noise on the
/// measured δ (each sample independent): of the true δ (m per m) and of the commanded ω
/// (rad/s per m). With an angle sensor of noise σ_β, the measured δ's noise is about
/// σ_β·l8·cos β (the box's depth below the line times σ_β).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NoiseGains {
    pub body_offset: f64,
    pub forearm_speed: f64,
}

/// One closed-loop pole: z, and the continuous-time mode it stands for (s = ln z / T).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Pole {
    pub z_re: f64,
    pub z_im: f64,
    /// |z|: below 1 decays.
    pub magnitude: f64,
    /// |Im s| / 2π (Hz) and −Re s / |s|; NaN for a pole at z = 0 (a pure delay).
    pub frequency_hz: f64,
    pub damping_ratio: f64,
}

impl Pole {
    fn from_z(z: Complex64, period: f64) -> Self {
        let magnitude = z.norm();
        let (frequency_hz, damping_ratio) = if magnitude > 1e-300 {
            let s = z.ln() / period;
            (s.im.abs() / core::f64::consts::TAU, -s.re / s.norm())
        } else {
            (f64::NAN, f64::NAN)
        };
        Pole {
            z_re: z.re,
            z_im: z.im,
            magnitude,
            frequency_hz,
            damping_ratio,
        }
    }
}

/// The loop's margins, each with the frequency it is found at; `None` where the loop gain
/// never crosses 1 (phase margin) or the phase never crosses −180° (gain margin).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Margins {
    /// The smallest |phase margin| over the gain crossovers (°, signed: negative is unstable).
    pub phase_margin_deg: Option<f64>,
    pub gain_crossover_hz: Option<f64>,
    /// The extra delay the loop tolerates at that crossover (s): phase margin / ω_c.
    pub delay_margin_s: Option<f64>,
    /// How far the loop gain may rise before a phase crossover reaches −1 (dB, > 0; the
    /// classic gain margin: Kp·10^(GM/20) is the ultimate gain), and where.
    pub gain_margin_db: Option<f64>,
    pub phase_crossover_hz: Option<f64>,
    /// How far it may fall (dB, < 0) before a phase crossover below the gain crossover
    /// reaches −1: a conditionally stable loop has one (the slip loop's, near the swing mode).
    pub gain_reduction_margin_db: Option<f64>,
    pub gain_reduction_crossover_hz: Option<f64>,
    /// min |1 + L| over frequency (the distance of the Nyquist plot from −1) and where.
    pub modulus_margin: f64,
    pub modulus_margin_hz: f64,
    /// How often |L| crosses 1: with more than one (a resonance), the phase margin at one
    /// crossover does not tell stability; the closed-loop poles do.
    pub gain_crossovers: usize,
}

/// One frequency of the loop's response.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrequencyPoint {
    pub hz: f64,
    /// L, P (from ω in rad/s to δ in m) and K (from δ in m to ω in rad/s) as complex numbers.
    pub loop_re: f64,
    pub loop_im: f64,
    pub plant_re: f64,
    pub plant_im: f64,
    pub controller_re: f64,
    pub controller_im: f64,
}

impl FrequencyPoint {
    pub fn loop_value(&self) -> Complex64 {
        Complex64::new(self.loop_re, self.loop_im)
    }
    pub fn plant_value(&self) -> Complex64 {
        Complex64::new(self.plant_re, self.plant_im)
    }
    pub fn controller_value(&self) -> Complex64 {
        Complex64::new(self.controller_re, self.controller_im)
    }
}

/// Gain in dB and phase in degrees of a complex response.
pub fn bode(v: Complex64) -> (f64, f64) {
    (20.0 * v.norm().log10(), v.arg().to_degrees())
}

/// Everything the analysis says about one loop.
#[derive(Clone, Debug, Serialize)]
pub struct LoopAnalysis {
    pub regime: Regime,
    pub margins: Margins,
    /// The closed loop's poles, largest |z| first.
    pub poles: Vec<Pole>,
    /// max |z| over the poles; the loop is stable when it is below 1.
    pub spectral_radius: f64,
    pub stable: bool,
    /// White noise on the measured δ, through the closed loop (None if unstable).
    pub noise: Option<NoiseGains>,
    pub frequency_response: Vec<FrequencyPoint>,
}

/// Lowest frequency of the response grid (Hz): well below the swing mode (≈ 0.6 Hz).
pub const LOWEST_HZ: f64 = 1e-3;
/// Points of the log-spaced grid from [`LOWEST_HZ`] to the Nyquist frequency.
pub const GRID_POINTS: usize = 1200;

/// Frequency response, margins and poles of `l`.
pub fn analyze(l: &Loop, regime: Regime) -> LoopAnalysis {
    let nyquist = 0.5 / l.period();
    let (lo, hi) = (LOWEST_HZ.ln(), (nyquist * 0.999).ln());
    let grid: Vec<f64> = (0..GRID_POINTS)
        .map(|k| (lo + (hi - lo) * k as f64 / (GRID_POINTS - 1) as f64).exp())
        .collect();
    let response: Vec<FrequencyPoint> = grid
        .iter()
        .map(|&hz| {
            let (p, k, lv) = l.parts_at_hz(hz);
            FrequencyPoint {
                hz,
                loop_re: lv.re,
                loop_im: lv.im,
                plant_re: p.re,
                plant_im: p.im,
                controller_re: k.re,
                controller_im: k.im,
            }
        })
        .collect();
    let margins = margins(l, &response);
    let poles = l.poles();
    // (Not f64::max, which drops a NaN: a NaN pole makes the radius NaN, so not stable.)
    let spectral_radius = poles.iter().map(|p| p.magnitude).fold(0.0, |r: f64, m| {
        if r.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            r.max(m)
        }
    });
    LoopAnalysis {
        regime,
        margins,
        noise: l.noise_gains(),
        stable: spectral_radius < 1.0 - 1e-12,
        spectral_radius,
        poles,
        frequency_response: response,
    }
}

/// The root of `f` between `a` and `b` (Hz, with f(a), f(b) of opposite signs), by
/// bisection in log frequency.
fn refine(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..60 {
        let m = (a * b).sqrt();
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    (a * b).sqrt()
}

fn margins(l: &Loop, response: &[FrequencyPoint]) -> Margins {
    let gain = |hz: f64| l.loop_at_hz(hz).norm().ln();
    let imag = |hz: f64| l.loop_at_hz(hz).im;
    let mut pm: Option<(f64, f64)> = None;
    // (dB, Hz) of the phase crossovers closest to 0 dB from above and from below.
    let mut gm: Option<(f64, f64)> = None;
    let mut reduction: Option<(f64, f64)> = None;
    let mut crossovers = 0;
    for w in response.windows(2) {
        let (p, q) = (w[0], w[1]);
        let (gp, gq) = (p.loop_value().norm().ln(), q.loop_value().norm().ln());
        if gp.is_finite() && gq.is_finite() && (gp > 0.0) != (gq > 0.0) {
            crossovers += 1;
            let hz = refine(&gain, p.hz, q.hz);
            let v = l.loop_at_hz(hz);
            // Phase margin: how far arg L is from −180°, in (−180°, 180°].
            let mut m = v.arg().to_degrees() + 180.0;
            if m > 180.0 {
                m -= 360.0;
            }
            if pm.is_none_or(|(best, _)| m.abs() < best.abs()) {
                pm = Some((m, hz));
            }
        }
        let (ip, iq) = (p.loop_im, q.loop_im);
        if ip.is_finite() && iq.is_finite() && (ip > 0.0) != (iq > 0.0) {
            let hz = refine(&imag, p.hz, q.hz);
            let v = l.loop_at_hz(hz);
            if v.re < 0.0 {
                let db = -20.0 * v.norm().log10();
                let slot = if db >= 0.0 { &mut gm } else { &mut reduction };
                if slot.is_none_or(|(best, _)| db.abs() < best.abs()) {
                    *slot = Some((db, hz));
                }
            }
        }
    }
    let (modulus_margin, modulus_margin_hz) = response
        .iter()
        .map(|p| ((p.loop_value() + 1.0).norm(), p.hz))
        .fold(
            (f64::INFINITY, f64::NAN),
            |a, b| if b.0 < a.0 { b } else { a },
        );
    Margins {
        phase_margin_deg: pm.map(|p| p.0),
        gain_crossover_hz: pm.map(|p| p.1),
        delay_margin_s: pm.map(|(m, hz)| m.to_radians() / (core::f64::consts::TAU * hz)),
        gain_margin_db: gm.map(|g| g.0),
        phase_crossover_hz: gm.map(|g| g.1),
        gain_reduction_margin_db: reduction.map(|g| g.0),
        gain_reduction_crossover_hz: reduction.map(|g| g.1),
        modulus_margin,
        modulus_margin_hz,
        gain_crossovers: crossovers,
    }
}

/// One point of a damping study: the closed loop in the slip regime with the swing damped
/// by `damping_ratio` of its mode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DampingPoint {
    pub damping_ratio: f64,
    pub spectral_radius: f64,
    pub phase_margin_deg: Option<f64>,
    pub stable: bool,
}

/// The slip loop of `model` at plan time `time` with the swing's damping set to
/// `ratio`·2√(kJ) (the viscous friction kept, the swing damping making up the rest).
pub fn slip_loop_with_damping(
    model: &Model,
    time: f64,
    pid: &LinearPid,
    ratio: f64,
) -> Result<(LinearPlant, Loop), AnalysisError> {
    let base = model
        .linearize(Regime::Slip, time)
        .map_err(|e| invalid("scenario", e.to_string()))?;
    let critical = 2.0 * (base.swing_stiffness * base.swing_inertia).sqrt();
    let mut m = model.clone();
    m.damping = ratio * critical - m.friction.viscous;
    let plant = m
        .linearize(Regime::Slip, time)
        .map_err(|e| invalid("scenario", e.to_string()))?;
    let l = Loop::new(
        &plant,
        pid,
        model.control_period,
        model.sensor.latency_periods,
    )?;
    Ok((plant, l))
}

/// The closed slip loop at each damping ratio of `ratios`, and the smallest ratio in
/// [0, 1] above which it is stable (by bisection between the grid's last unstable and
/// first stable points; `None` if the grid has no such change).
pub fn damping_study(
    model: &Model,
    time: f64,
    pid: &LinearPid,
    ratios: &[f64],
) -> Result<(Vec<DampingPoint>, Option<f64>), AnalysisError> {
    let point = |r: f64| -> Result<DampingPoint, AnalysisError> {
        let (_, l) = slip_loop_with_damping(model, time, pid, r)?;
        let a = analyze(&l, Regime::Slip);
        Ok(DampingPoint {
            damping_ratio: r,
            spectral_radius: a.spectral_radius,
            phase_margin_deg: a.margins.phase_margin_deg,
            stable: a.stable,
        })
    };
    let points: Vec<DampingPoint> = ratios.iter().map(|&r| point(r)).collect::<Result<_, _>>()?;
    let mut boundary = None;
    for w in points.windows(2) {
        if !w[0].stable && w[1].stable {
            let (mut a, mut b) = (w[0].damping_ratio, w[1].damping_ratio);
            for _ in 0..40 {
                let m = 0.5 * (a + b);
                if point(m)?.stable {
                    b = m;
                } else {
                    a = m;
                }
            }
            boundary = Some(b);
        }
    }
    Ok((points, boundary))
}

#[cfg(test)]
mod tests;

//! Scenario files (TOML): everything that defines one simulated crossing, with every
//! physical parameter an explicit SI field so a run can be set up identically in
//! another simulator. Unknown fields are errors; every value is validated.

use antisway_model::Robot;
use serde::{Deserialize, Serialize};

use crate::dynamics::SwingCoefficients;
use crate::env::{Friction, Wind, WindShape};
use crate::plan::Trajectory;
use crate::sim::{Model, Sensor, Servo};
use crate::SimError;

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// Simulated time (s); a whole number of control periods.
    pub duration: f64,
    /// Seed of every random draw (turbulence, friction profile, sensor noise).
    pub seed: u64,
    pub robot: RobotSection,
    pub plan: PlanSection,
    pub friction: FrictionSection,
    pub swing: SwingSection,
    pub wind: WindSection,
    pub sensor: SensorSection,
    pub servo: ServoSection,
    pub integration: IntegrationSection,
    /// The controller's description (the format of `antisway-control`'s `ControllerConfig`);
    /// empty = no control. The simulator does not read it; the caller builds the controller.
    pub controller: toml::Table,
    /// Written by `antisway calibrate`: what was fitted, to what, with which residual.
    pub calibration: toml::Table,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            name: String::new(),
            description: String::new(),
            duration: 41.05,
            seed: 0,
            robot: RobotSection::default(),
            plan: PlanSection::default(),
            friction: FrictionSection::default(),
            swing: SwingSection::default(),
            wind: WindSection::default(),
            sensor: SensorSection::default(),
            servo: ServoSection::default(),
            integration: IntegrationSection::default(),
            controller: toml::Table::new(),
            calibration: toml::Table::new(),
        }
    }
}

/// The robot: the paper's Table 1 robot unless `file` names a robot file (read by the
/// caller); each field here overrides one parameter (SI units, names of `antisway_model::Robot`).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSection {
    pub file: Option<String>,
    /// Extra mass carried at the control box centre (kg).
    pub payload_mass: f64,
    pub box_arm_length: Option<f64>,
    pub rear_arm_centroid: Option<f64>,
    pub rear_wheel_distance: Option<f64>,
    pub forearm_length: Option<f64>,
    pub forearm_centroid_from_line: Option<f64>,
    pub line_radius: Option<f64>,
    pub box_mass: Option<f64>,
    pub forearm_mass: Option<f64>,
    pub rear_arm_mass: Option<f64>,
    pub forearm_wheel_mass: Option<f64>,
    pub rear_wheel_mass: Option<f64>,
    /// Link inertias about their own centroids (kg·m²).
    pub box_inertia: Option<f64>,
    pub forearm_inertia: Option<f64>,
    pub rear_arm_inertia: Option<f64>,
    pub gravity: Option<f64>,
}

/// The crossing plan (Fig. 2, timing of Fig. 10): θ5 rises from 0 to `rear_pitch_peak`
/// between `rise_start` and `rise_end` and returns to 0 by `return_end` (minimum-jerk
/// moves), unless `trajectory` names a CSV file (read by the caller).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PlanSection {
    /// θ1 at the start (rad).
    pub forearm_pitch: f64,
    /// θ5 amplitude (rad).
    pub rear_pitch_peak: f64,
    pub rise_start: f64,
    pub rise_end: f64,
    pub return_end: f64,
    /// Move shape: "trapezoid" (smoothed trapezoidal speed, the default) or "minimum-jerk".
    pub shape: PlanShape,
    /// Speed ramp time of the trapezoid's corners (s).
    pub ramp_time: f64,
    pub trajectory: Option<String>,
    /// θ5 at the start (rad) when the CSV gives rates.
    pub initial_rear_pitch: f64,
    /// The forearm's crossing after the rear arm's (the second half of Fig. 2), as
    /// `[plan.forearm_crossing]`; absent = only the rear arm crosses (the paper's runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forearm_crossing: Option<ForearmCrossingSection>,
}

/// The forearm's crossing (phase 2 of a whole crossing, see `crate::crossing`): after the
/// rear arm's phase the rear arm grips and the physical forearm pitch θ1 leans out by
/// `forearm_pitch_peak` and returns, with the rear plan's move shape (`plan.shape`,
/// `plan.ramp_time`). Times are seconds after the switch (the end of the rear arm's phase,
/// `duration`); unset values repeat the rear arm's (`plan.rear_pitch_peak`,
/// `plan.rise_start`, …, and the scenario's `duration`).
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ForearmCrossingSection {
    /// θ1 lean (rad) from the aligned pose at the switch; positive leans the forearm to +x,
    /// the side the rear arm leans to with θ5 > 0.
    pub forearm_pitch_peak: Option<f64>,
    pub rise_start: Option<f64>,
    pub rise_end: Option<f64>,
    pub return_end: Option<f64>,
    /// Length of the forearm's phase (s).
    pub duration: Option<f64>,
}

impl Default for PlanSection {
    fn default() -> Self {
        PlanSection {
            forearm_pitch: 0.0,
            rear_pitch_peak: 0.2,
            rise_start: 5.0,
            rise_end: 22.0,
            return_end: 35.0,
            shape: PlanShape::Trapezoid,
            ramp_time: 1.0,
            trajectory: None,
            initial_rear_pitch: 0.0,
            forearm_crossing: None,
        }
    }
}

/// Wheel–line friction about the line.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FrictionSection {
    /// Static limit f_max·r (N·m), mean along the line.
    pub static_torque: f64,
    /// Sliding torque (N·m), ≤ static.
    pub kinetic_torque: f64,
    /// Viscous torque per slip rate (N·m·s/rad).
    pub viscous: f64,
    /// Along-line variation: standard deviation of the log of the limit's factor (0 = constant).
    pub variation: f64,
    /// Correlation length of the variation along the line (m).
    pub variation_length: f64,
    /// Speed at which the wheel's contact point advances along the line (m/s).
    pub wheel_speed: f64,
}

impl Default for FrictionSection {
    fn default() -> Self {
        FrictionSection {
            static_torque: 1.0,
            kinetic_torque: 1.0,
            viscous: 0.0,
            variation: 0.0,
            variation_length: 0.05,
            wheel_speed: 0.02,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SwingSection {
    /// Viscous damping of the swing (N·m·s/rad) on the forearm's slip rate.
    pub damping: f64,
    /// φ at the start (rad).
    pub initial_body_tilt: f64,
}

impl Default for SwingSection {
    fn default() -> Self {
        SwingSection {
            damping: 0.0,
            initial_body_tilt: 0.0,
        }
    }
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PlanShape {
    Trapezoid,
    MinimumJerk,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum WindSide {
    None,
    Tail,
    Head,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum WindProfile {
    Window,
    Fan,
}

/// Wind on the robot. Either `force` (N) or `speed` (m/s, then F = ½ρAV², Eq. 12) sets
/// the peak; `force_factor` and `height_above_box` are the wind's effective action.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct WindSection {
    pub side: WindSide,
    pub profile: WindProfile,
    pub force: Option<f64>,
    pub speed: Option<f64>,
    /// A (m²) and ρ (kg/m³) of Eq. 12.
    pub area: f64,
    pub air_density: f64,
    /// Multiplies the force (dimensionless).
    pub force_factor: f64,
    /// Where the resultant acts: this far above the box centre along the box's up axis (m).
    pub height_above_box: f64,
    /// Window: start (s), duration (s), raised-cosine edge time (s; 0 = step).
    pub start: f64,
    pub duration: f64,
    pub edge: f64,
    /// Fan: time of the peak (s) and half-width of the fan-shaped field (s).
    pub fan_centre: f64,
    pub fan_half_width: f64,
    /// Dryden turbulence: σ_u / V, and length scale L_u (m).
    pub turbulence_intensity: f64,
    pub turbulence_length: f64,
    /// A discrete gust on top: speed + A/2·(1 − cos 2π(t − start)/duration), A in m/s
    /// (0 = none), start and duration in s.
    pub gust_amplitude: f64,
    pub gust_start: f64,
    pub gust_duration: f64,
}

impl Default for WindSection {
    fn default() -> Self {
        WindSection {
            side: WindSide::None,
            profile: WindProfile::Window,
            force: None,
            speed: None,
            area: 0.168,
            air_density: 1.225,
            force_factor: 1.0,
            height_above_box: 0.0,
            start: 15.0,
            duration: 10.0,
            edge: 0.0,
            fan_centre: 22.0,
            fan_half_width: 15.0,
            turbulence_intensity: 0.0,
            turbulence_length: 20.0,
            gust_amplitude: 0.0,
            gust_start: 20.0,
            gust_duration: 2.0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// β noise standard deviation (rad), bias (rad), resolution (rad), delay (s).
    pub noise_std: f64,
    pub bias: f64,
    pub quantisation: f64,
    pub latency: f64,
    /// Time constant of the dδ/dt filter (s).
    pub rate_filter_time: f64,
}

impl Default for SensorSection {
    fn default() -> Self {
        SensorSection {
            noise_std: 0.0,
            bias: 0.0,
            quantisation: 0.0,
            latency: 0.0,
            rate_filter_time: 0.005,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ServoSection {
    /// Speed lag (s), speed limit (rad/s), hard stops (rad).
    pub time_constant: f64,
    pub max_speed: f64,
    pub min_angle: f64,
    pub max_angle: f64,
}

impl Default for ServoSection {
    fn default() -> Self {
        let lim = 60f64.to_radians();
        ServoSection {
            time_constant: 0.01,
            max_speed: 1.0,
            min_angle: -lim,
            max_angle: lim,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct IntegrationSection {
    /// Controller rate (Hz).
    pub control_rate: f64,
    /// RK4 plant steps per control period.
    pub substeps: usize,
}

impl Default for IntegrationSection {
    fn default() -> Self {
        IntegrationSection {
            control_rate: 1000.0,
            substeps: 1,
        }
    }
}

/// More control periods than this is surely a mistake (80 bytes each in a trace).
pub const MAX_PERIODS: f64 = 1e8;

/// Most plant steps in one run (periods × substeps): about a minute of the general step.
pub const MAX_PLANT_STEPS: f64 = 1e9;

/// Longest sensor delay line, in control periods (8 bytes each): 1000 s at 1 kHz.
pub const MAX_LATENCY_PERIODS: f64 = 1e6;

/// Largest table the seeded friction profile or turbulence may hold (8 bytes a sample).
pub const MAX_TABLE_SAMPLES: f64 = 1e7;

/// Largest β noise σ, |bias| and resolution (rad, ≈ 5.7°): a sensor this coarse hides a
/// whole paper-sized swing (β ≈ 0.06 rad), so a larger value is a unit slip, not a sensor.
pub const MAX_SENSOR_ANGLE: f64 = 0.1;

/// The first array of `raw` (a TOML document as written) longer than the same array of
/// `read` (the document as serde kept it), as (dotted path, entries given, entries taken):
/// a fixed-size array such as `[f64; 2]` takes its first entries and drops the rest without
/// a word from serde.
pub fn extra_array_entries(
    raw: &toml::Value,
    read: &toml::Value,
    path: &str,
) -> Option<(String, usize, usize)> {
    let at = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match (raw, read) {
        (toml::Value::Table(r), toml::Value::Table(d)) => r
            .iter()
            .find_map(|(k, v)| d.get(k).and_then(|w| extra_array_entries(v, w, &at(k)))),
        (toml::Value::Array(r), toml::Value::Array(d)) => {
            if r.len() > d.len() {
                return Some((path.to_string(), r.len(), d.len()));
            }
            r.iter()
                .zip(d)
                .enumerate()
                .find_map(|(i, (v, w))| extra_array_entries(v, w, &at(&i.to_string())))
        }
        _ => None,
    }
}

/// A number for a message: plain when readable, in e-notation when it would print
/// hundreds of digits (1e300) or many leading zeros.
fn num(v: f64) -> String {
    readable(v, None)
}

/// [`num`] to four decimals.
fn short(v: f64) -> String {
    readable(v, Some(4))
}

/// `v` for a message: plain when readable, in e-notation otherwise (1e300 would print 301
/// digits, 1e-320 hundreds of zeros); with `decimals` if given. Every command's messages
/// use it (re-exported as `antisway_sim::readable_number`).
pub fn readable(v: f64, decimals: Option<usize>) -> String {
    antisway_model::Readable(v, decimals).to_string()
}

fn check(field: &str, v: f64, ok: bool, what: &str) -> Result<(), SimError> {
    if !v.is_finite() || !ok {
        return Err(SimError::invalid(field, format!("{what}, got {}", num(v))));
    }
    Ok(())
}

/// Plausibility ceilings of the scenario's physical values, as the robot file's
/// (`antisway_model::validate`): far beyond any line robot's conditions, yet small enough
/// that the swing's sums and products stay finite — 1e308 in one of them let the run start
/// and fail as "the plant's state became NaN" without naming the value.
pub const MAX_TORQUE: f64 = 1e5;
/// N·m·s/rad, for the viscous friction and the swing damping.
pub const MAX_DAMPING: f64 = 1e6;
/// N and m/s of the wind (a 1000 m/s wind is three times the speed of sound).
pub const MAX_WIND_FORCE: f64 = 1e6;
pub const MAX_WIND_SPEED: f64 = 1000.0;
/// Times of the plan and the wind (s): a year.
pub const MAX_TIME: f64 = 3.2e7;
/// The control rate's range (Hz): a period from 1000 s to 1 µs.
pub const MIN_CONTROL_RATE: f64 = 1e-3;
pub const MAX_CONTROL_RATE: f64 = 1e6;
/// The servo's slowest lag (s): beyond it τ(1 − e^(−h/τ)) loses the joint's motion to
/// rounding (a lag of 1e20 s moved the joint as an ideal servo).
pub const MAX_SERVO_TIME_CONSTANT: f64 = 1e3;
/// The finest angle sensor (rad): 0 (none) or at least this, a 2³²-count encoder being
/// 1.5e-9 rad (a resolution of 1e-320 rad made δ/q infinite and the measurement NaN).
pub const MIN_SENSOR_QUANTISATION: f64 = 1e-12;

/// The floor of the lengths that must be positive (m): a micrometre, the robot file's.
pub const MIN_POSITIVE_LENGTH: f64 = antisway_model::MIN_LENGTH;
/// The floor of the durations that must be positive (s): 1 µs, the shortest control period.
pub const MIN_POSITIVE_TIME: f64 = 1e-6;
/// The slowest the wheel's contact point may advance along the line (m/s).
pub const MIN_WHEEL_SPEED: f64 = 1e-6;
/// The longest correlation length of the friction's variation along the line (m).
pub const MAX_VARIATION_LENGTH: f64 = 1e6;
/// The fastest the wheel's contact point may advance along the line (m/s).
pub const MAX_WHEEL_SPEED: f64 = 100.0;
/// The wind's smallest area (m²): a square millimetre, the robot file's floor of the box's
/// wind area.
pub const MIN_WIND_AREA: f64 = antisway_model::MIN_AREA;
/// The thinnest air (kg/m³): the air 50 km up (sea level's is 1.225 kg/m³).
pub const MIN_AIR_DENSITY: f64 = 1e-3;

/// `v` within `[0, max]` (the `what` of the message says the unit): finite values beyond a
/// ceiling are refused naming it.
fn at_most(field: &str, v: f64, max: f64, unit: &str) -> Result<(), SimError> {
    check(
        field,
        v,
        (0.0..=max).contains(&v),
        &format!("must be finite, ≥ 0 and at most {} {unit}", num(max)),
    )
}

/// `v` within `[min, max]`, `min` > 0: the floor of a field that must be positive, so that
/// a subnormal value (0 in all but name, or a quotient's overflow) is refused as 0 is.
fn within(field: &str, v: f64, min: f64, max: f64, unit: &str) -> Result<(), SimError> {
    check(
        field,
        v,
        (min..=max).contains(&v),
        &format!(
            "must be finite and within {} … {} {unit}",
            num(min),
            num(max)
        ),
    )
}

/// |v| ≤ max.
fn magnitude_at_most(field: &str, v: f64, max: f64, unit: &str) -> Result<(), SimError> {
    check(
        field,
        v,
        v.abs() <= max,
        &format!("must be finite and within ±{} {unit}", num(max)),
    )
}

/// β noise, bias and resolution: finite, within ±MAX_SENSOR_ANGLE (≥ 0 unless `signed`).
fn sensor_angle(field: &str, v: f64, signed: bool) -> Result<(), SimError> {
    let lo = if signed { -MAX_SENSOR_ANGLE } else { 0.0 };
    if !(lo..=MAX_SENSOR_ANGLE).contains(&v) {
        return Err(SimError::invalid(
            field,
            format!(
                "{} rad is not a plausible angle sensor: must be finite and within {lo}…{MAX_SENSOR_ANGLE} rad (a sensor coarser than ≈ 5.7° would hide the whole swing); is the value in degrees?",
                num(v)
            ),
        ));
    }
    Ok(())
}

fn nonneg(field: &str, v: f64) -> Result<(), SimError> {
    check(field, v, v >= 0.0, "must be finite and ≥ 0")
}

fn positive(field: &str, v: f64) -> Result<(), SimError> {
    check(field, v, v > 0.0, "must be finite and > 0")
}

impl Scenario {
    /// Parses a scenario from TOML text (unknown fields are errors).
    pub fn from_toml_str(text: &str) -> Result<Self, SimError> {
        let scenario: Scenario = toml::from_str(text)
            .map_err(|e| SimError::Parse(antisway_model::plain_toml_message(&e.to_string())))?;
        let raw: toml::Value = toml::from_str(text).map_err(|e| SimError::Parse(e.to_string()))?;
        if let Ok(read) = toml::Value::try_from(&scenario) {
            if let Some((field, given, taken)) = extra_array_entries(&raw, &read, "") {
                return Err(SimError::invalid(
                    &field,
                    format!("has {given} entries but takes {taken}; remove the extra ones"),
                ));
            }
        }
        Ok(scenario)
    }

    /// Why the scenario key `key` (a dotted path, as `--set` names it) is not read by a run
    /// of this scenario, if it is not: a wind value without a wind side, the trapezoid's
    /// ramp time with another shape, the start pitch of a rate trajectory without one
    /// (`trajectory`: whether a trajectory CSV replaces the plan). For a caller to note
    /// an edit that changes nothing.
    pub fn unread_key(&self, key: &[String], trajectory: bool) -> Option<String> {
        let key: Vec<&str> = key.iter().map(String::as_str).collect();
        match key.as_slice() {
            ["wind", k] if *k != "side" && self.wind.side == WindSide::None => {
                Some("wind.side = \"none\": no wind blows, so no wind value is read".into())
            }
            // Read by one wind profile only.
            ["wind", "start" | "duration" | "edge"] if self.wind.profile == WindProfile::Fan => {
                Some("wind.profile = \"fan\": the fan's field is set by fan_centre and fan_half_width".into())
            }
            ["wind", "fan_centre" | "fan_half_width"]
                if self.wind.profile == WindProfile::Window =>
            {
                Some("wind.profile = \"window\": the window is set by start, duration and edge".into())
            }
            ["wind", "gust_start" | "gust_duration"] if self.wind.gust_amplitude == 0.0 => {
                Some("wind.gust_amplitude = 0: there is no gust".into())
            }
            ["wind", "turbulence_length"] if self.wind.turbulence_intensity == 0.0 => {
                Some("wind.turbulence_intensity = 0: there is no turbulence".into())
            }
            // With the force given, V = √(F/½ρA) and the force is ½ρAV² again: A and ρ
            // cancel, unless a gust (added in m/s) or turbulence (its correlation time L/V)
            // acts on the speed itself.
            ["wind", "area" | "air_density"]
                if self.wind.force.is_some()
                    && self.wind.gust_amplitude == 0.0
                    && self.wind.turbulence_intensity == 0.0 =>
            {
                Some("wind.force is given, so V = √(F/½ρA) and ½ρAV² is that force again: A and ρ cancel; they matter with wind.speed, a gust or turbulence".into())
            }
            ["plan", "ramp_time"] if self.plan.shape != PlanShape::Trapezoid => Some(format!(
                "plan.shape = \"{}\": only the trapezoid shape has a ramp time",
                match self.plan.shape {
                    PlanShape::Trapezoid => "trapezoid",
                    PlanShape::MinimumJerk => "minimum-jerk",
                }
            )),
            ["plan", "initial_rear_pitch"] if !trajectory => Some(
                "it is the start pitch of a trajectory CSV of rates (`time,rear_rate`), and no trajectory replaces the plan".into(),
            ),
            _ => None,
        }
    }

    /// What this scenario sets to happen at or after the run's end, so that it never does
    /// (a wind window, a gust or the rear arm's rise starting past `duration`): one sentence
    /// each, for a caller to show as notes. Not errors — a run cut short on purpose is valid.
    pub fn beyond_the_run(&self) -> Vec<String> {
        let end = self.duration;
        let w = &self.wind;
        let mut out = Vec::new();
        // A duration that is itself invalid is the model's error to report, not a note on
        // everything that would start after it.
        if !(end.is_finite() && end > 0.0) {
            return out;
        }
        let blows = w.side != WindSide::None
            && (w.force.is_some_and(|f| f != 0.0) || w.speed.is_some_and(|v| v != 0.0));
        let wind_from = match w.profile {
            WindProfile::Window => ("wind.start", w.start),
            WindProfile::Fan => (
                "wind.fan_centre − wind.fan_half_width",
                w.fan_centre - w.fan_half_width,
            ),
        };
        if blows && w.profile == WindProfile::Window && w.duration == 0.0 {
            out.push("wind.duration = 0 s: the wind window is empty, the wind never blows".into());
        } else if blows && wind_from.1 >= end {
            out.push(format!(
                "{} = {} s is at or after the run's end (duration = {} s): the wind never blows",
                wind_from.0,
                num(wind_from.1),
                num(end)
            ));
        }
        if w.gust_amplitude != 0.0 && w.gust_start >= end {
            out.push(format!(
                "wind.gust_start = {} s is at or after the run's end (duration = {} s): the gust never comes",
                num(w.gust_start),
                num(end)
            ));
        }
        if self.plan.trajectory.is_none() && self.plan.rise_start >= end {
            out.push(format!(
                "plan.rise_start = {} s is at or after the run's end (duration = {} s): the rear arm never moves",
                num(self.plan.rise_start),
                num(end)
            ));
        }
        out
    }

    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a scenario always serialises")
    }

    /// The robot this scenario describes, starting from `base` (the paper's robot or a
    /// robot file read by the caller), with the overrides and payload applied.
    pub fn robot(&self, base: &Robot) -> Result<Robot, SimError> {
        let s = &self.robot;
        let mut r = base.clone();
        let set = |name: &str,
                   v: Option<f64>,
                   slot: &mut f64,
                   positive_only: bool|
         -> Result<(), SimError> {
            if let Some(v) = v {
                let field = format!("robot.{name}");
                if positive_only {
                    positive(&field, v)?
                } else {
                    nonneg(&field, v)?
                }
                *slot = v;
            }
            Ok(())
        };
        set(
            "box_arm_length",
            s.box_arm_length,
            &mut r.box_arm_length,
            false,
        )?;
        set(
            "rear_arm_centroid",
            s.rear_arm_centroid,
            &mut r.rear_arm_centroid,
            false,
        )?;
        set(
            "rear_wheel_distance",
            s.rear_wheel_distance,
            &mut r.rear_wheel_distance,
            false,
        )?;
        set(
            "forearm_length",
            s.forearm_length,
            &mut r.forearm_length,
            true,
        )?;
        set(
            "forearm_centroid_from_line",
            s.forearm_centroid_from_line,
            &mut r.forearm_centroid_from_line,
            false,
        )?;
        set("line_radius", s.line_radius, &mut r.line_radius, true)?;
        set("box_mass", s.box_mass, &mut r.box_mass, true)?;
        set("forearm_mass", s.forearm_mass, &mut r.forearm_mass, false)?;
        set(
            "rear_arm_mass",
            s.rear_arm_mass,
            &mut r.rear_arm_mass,
            false,
        )?;
        set(
            "forearm_wheel_mass",
            s.forearm_wheel_mass,
            &mut r.forearm_wheel_mass,
            false,
        )?;
        set(
            "rear_wheel_mass",
            s.rear_wheel_mass,
            &mut r.rear_wheel_mass,
            false,
        )?;
        set("box_inertia", s.box_inertia, &mut r.box_inertia, false)?;
        set(
            "forearm_inertia",
            s.forearm_inertia,
            &mut r.forearm_inertia,
            false,
        )?;
        set(
            "rear_arm_inertia",
            s.rear_arm_inertia,
            &mut r.rear_arm_inertia,
            false,
        )?;
        set("gravity", s.gravity, &mut r.gravity, true)?;
        // Within a link's mass ceiling, so that a refusal names the payload, not box_mass.
        at_most(
            "robot.payload_mass",
            s.payload_mass,
            antisway_model::MAX_MASS,
            "kg",
        )?;
        r.box_mass += s.payload_mass;
        // The overrides make a robot of their own: it must pass a robot file's checks.
        // (Without any, `base` is used as given: it may be a derived view such as the
        // mirrored robot of the forearm's crossing, whose rear wheel may weigh nothing.)
        if r == *base {
            return Ok(r);
        }
        r.validate().map_err(|e| {
            SimError::invalid(
                "robot",
                format!(
                    "the robot with this scenario's [robot] overrides (payload_mass added to box_mass): {e}"
                ),
            )
        })?;
        Ok(r)
    }

    /// The built-in θ5 plan of this scenario.
    pub fn rear_plan(&self) -> Result<Trajectory, SimError> {
        let p = &self.plan;
        check(
            "plan.rear_pitch_peak",
            p.rear_pitch_peak,
            true,
            "must be finite",
        )?;
        nonneg("plan.rise_start", p.rise_start)?;
        for (field, t) in [
            ("plan.rise_start", p.rise_start),
            ("plan.rise_end", p.rise_end),
            ("plan.return_end", p.return_end),
        ] {
            at_most(field, t, MAX_TIME, "s")?;
        }
        if !(p.rise_start < p.rise_end && p.rise_end < p.return_end) {
            return Err(SimError::invalid(
                "plan",
                format!(
                    "needs rise_start < rise_end < return_end, got {} s, {} s, {} s",
                    num(p.rise_start),
                    num(p.rise_end),
                    num(p.return_end)
                ),
            ));
        }
        let moves = [
            (p.rise_start, p.rise_end, p.rear_pitch_peak),
            (p.rise_end, p.return_end, 0.0),
        ];
        match p.shape {
            PlanShape::MinimumJerk => Trajectory::moves(0.0, &moves),
            PlanShape::Trapezoid => Trajectory::trapezoid_moves(0.0, &moves, p.ramp_time),
        }
    }

    /// Builds the model with the paper's robot and the built-in plan. Scenarios naming a
    /// robot file or a trajectory CSV need [`Scenario::build_with`] (the caller reads files).
    pub fn build(&self) -> Result<Model, SimError> {
        if let Some(f) = &self.robot.file {
            return Err(SimError::invalid(
                "robot.file",
                format!("`{f}`: this command does not read robot files (it runs the paper's robot); remove `robot.file`, or use a command that reads it (simulate, sweep, analyze)"),
            ));
        }
        if let Some(f) = &self.plan.trajectory {
            return Err(SimError::invalid(
                "plan.trajectory",
                format!("`{f}`: this command does not read trajectory files (it runs the built-in plan); remove `plan.trajectory`, or use a command that reads it (simulate, sweep)"),
            ));
        }
        self.build_with(&Robot::paper(), None)
    }

    /// The control period (s), 1 / `integration.control_rate`, the rate checked to lie
    /// within [`MIN_CONTROL_RATE`] … [`MAX_CONTROL_RATE`] (the forearm's crossing divides by
    /// it too: a rate of 0 made its phase "shorter than one control period (inf s)").
    pub fn control_period(&self) -> Result<f64, SimError> {
        let rate = self.integration.control_rate;
        check(
            "integration.control_rate",
            rate,
            (MIN_CONTROL_RATE..=MAX_CONTROL_RATE).contains(&rate),
            &format!(
                "must be within {} … {} Hz (a control period from 1000 s to 1 µs; the paper's is 1 kHz)",
                num(MIN_CONTROL_RATE),
                num(MAX_CONTROL_RATE)
            ),
        )?;
        Ok(1.0 / rate)
    }

    /// Builds the model from a base robot and, optionally, a θ5 trajectory replacing the plan.
    pub fn build_with(
        &self,
        base: &Robot,
        rear_trajectory: Option<Trajectory>,
    ) -> Result<Model, SimError> {
        let robot = self.robot(base)?;
        let (rear_plan, what) = match rear_trajectory {
            Some(t) => (t, "plan.trajectory"),
            None => (self.rear_plan()?, "plan.rear_pitch_peak"),
        };
        let (lo, hi) = rear_plan.range();
        if let Some((t, v)) =
            rear_plan.first_outside(robot.rear_pitch_min - 1e-12, robot.rear_pitch_max + 1e-12)
        {
            return Err(SimError::invalid(
                what,
                format!(
                    "θ5 reaches {}…{} rad, outside the robot's rear-pitch range {:.4}…{:.4} rad (first at t = {t:.3} s, θ5 = {} rad)",
                    short(lo), short(hi), robot.rear_pitch_min, robot.rear_pitch_max, short(v)
                ),
            ));
        }
        check(
            "plan.forearm_pitch",
            self.plan.forearm_pitch,
            true,
            "must be finite",
        )?;
        check(
            "plan.initial_rear_pitch",
            self.plan.initial_rear_pitch,
            self.plan.initial_rear_pitch.is_finite(),
            "must be finite (rad)",
        )?;
        // Checked whatever the shape, so that a bad value is never silently unused.
        at_most("plan.ramp_time", self.plan.ramp_time, MAX_TIME, "s")?;
        // integration
        let ig = &self.integration;
        let period = self.control_period()?;
        if ig.substeps == 0 {
            return Err(SimError::invalid(
                "integration.substeps",
                "must be at least 1",
            ));
        }
        positive("duration", self.duration)?;
        let periods_f = self.duration / period;
        let periods = periods_f.round();
        if periods > MAX_PERIODS {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "{} s at {} Hz is {periods:.3e} control periods; at most {MAX_PERIODS:.0e} are allowed",
                    num(self.duration), num(ig.control_rate)
                ),
            ));
        }
        // (A run of no period ran and reported a peak of 0: duration = 1e-9 s, or a control
        // rate of 1e-10 Hz.)
        if periods < 1.0 {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "{} s is shorter than one control period ({} s at integration.control_rate = {} Hz); a run needs at least one",
                    num(self.duration),
                    num(period),
                    num(ig.control_rate)
                ),
            ));
        }
        let steps = periods * ig.substeps as f64;
        if steps > MAX_PLANT_STEPS {
            return Err(SimError::invalid(
                "integration.substeps",
                format!(
                    "{} substeps × {periods:.0} control periods is {steps:.3e} plant steps; at most {MAX_PLANT_STEPS:.0e} are allowed (the convergence test needs only 10 substeps)",
                    ig.substeps
                ),
            ));
        }
        if (periods_f - periods).abs() > 1e-6 * periods.max(1.0) {
            return Err(SimError::invalid(
                "duration",
                format!(
                    "{} s is not a whole number of control periods ({} s); use e.g. {} s",
                    self.duration,
                    period,
                    periods * period
                ),
            ));
        }
        // friction
        let f = &self.friction;
        at_most("friction.static_torque", f.static_torque, MAX_TORQUE, "N·m")?;
        at_most(
            "friction.kinetic_torque",
            f.kinetic_torque,
            MAX_TORQUE,
            "N·m",
        )?;
        if f.kinetic_torque > f.static_torque {
            return Err(SimError::invalid(
                "friction.kinetic_torque",
                format!(
                    "{} N·m exceeds friction.static_torque = {} N·m: sliding friction cannot exceed breakaway friction; make kinetic_torque at most static_torque",
                    num(f.kinetic_torque),
                    num(f.static_torque)
                ),
            ));
        }
        at_most("friction.viscous", f.viscous, MAX_DAMPING, "N·m·s/rad")?;
        // σ of ln(factor): 5 is a factor e⁵ ≈ 150 either way at one σ.
        at_most(
            "friction.variation",
            f.variation,
            5.0,
            "(σ of the log of the factor)",
        )?;
        // Floors and ceilings (checked whatever the variation, so that a bad value is never
        // silently unused): 5e-324 and 1e300 were accepted, the one 0 in all but name.
        within(
            "friction.variation_length",
            f.variation_length,
            MIN_POSITIVE_LENGTH,
            MAX_VARIATION_LENGTH,
            "m (a micrometre to 1000 km, longer than any span of line)",
        )?;
        within(
            "friction.wheel_speed",
            f.wheel_speed,
            MIN_WHEEL_SPEED,
            MAX_WHEEL_SPEED,
            "m/s (a micrometre a second to 360 km/h; the paper's robot advances at 0.02 m/s)",
        )?;
        if f.variation > 0.0 {
            // Friction::profile samples every variation_length/10 of line travelled.
            let samples = self.duration * f.wheel_speed * 10.0 / f.variation_length;
            if samples > MAX_TABLE_SAMPLES {
                return Err(SimError::invalid(
                    "friction.variation_length",
                    format!(
                        "{} m over {} m of line (duration × friction.wheel_speed) needs {samples:.3e} profile samples; at most {MAX_TABLE_SAMPLES:.0e}: use a longer variation_length, a lower wheel_speed or a shorter duration",
                        num(f.variation_length),
                        num(self.duration * f.wheel_speed)
                    ),
                ));
            }
        }
        let friction = Friction {
            static_torque: f.static_torque,
            kinetic_torque: f.kinetic_torque,
            viscous: f.viscous,
            profile: Friction::profile(
                self.seed,
                self.duration,
                f.variation,
                f.variation_length,
                f.wheel_speed,
            ),
        };
        at_most(
            "swing.damping",
            self.swing.damping,
            MAX_DAMPING,
            "N·m·s/rad",
        )?;
        check(
            "swing.initial_body_tilt",
            self.swing.initial_body_tilt,
            self.swing.initial_body_tilt.abs() < 1.5,
            "must be finite and within ±1.5 rad",
        )?;
        // wind
        let w = &self.wind;
        // (Floors: with the force given, V = √(F/½ρA), and ½ρA of 5e-324 m² underflowed to
        // 0: V was infinite and the wind force NaN, a run "diverged" naming no field.)
        check(
            "wind.area",
            w.area,
            (MIN_WIND_AREA..=antisway_model::MAX_AREA).contains(&w.area),
            &format!(
                "must be finite and within {} … {} m² (a square millimetre to a hundred square metres; the paper's box is 0.168 m²)",
                num(MIN_WIND_AREA),
                num(antisway_model::MAX_AREA)
            ),
        )?;
        // Water is 1000 kg/m³.
        check(
            "wind.air_density",
            w.air_density,
            (MIN_AIR_DENSITY..=1000.0).contains(&w.air_density),
            &format!(
                "must be finite and within {} … 1000 kg/m³ (air at sea level is 1.225 kg/m³, 50 km up 0.001; water is 1000)",
                num(MIN_AIR_DENSITY)
            ),
        )?;
        at_most("wind.force_factor", w.force_factor, 1000.0, "")?;
        magnitude_at_most(
            "wind.height_above_box",
            w.height_above_box,
            antisway_model::MAX_LENGTH,
            "m",
        )?;
        at_most("wind.start", w.start, MAX_TIME, "s")?;
        at_most("wind.duration", w.duration, MAX_TIME, "s")?;
        at_most("wind.edge", w.edge, MAX_TIME, "s")?;
        // The rise runs from start to start + edge and the fall from the window's end: an
        // edge longer than the window would cut the rise short with a jump down.
        if w.profile == WindProfile::Window && w.edge > w.duration {
            return Err(SimError::invalid(
                "wind.edge",
                format!(
                    "{} s is longer than the window (wind.duration = {} s): the wind would rise past the window's end and then drop; make the edge at most the duration",
                    crate::readable_number(w.edge, None),
                    crate::readable_number(w.duration, None)
                ),
            ));
        }
        magnitude_at_most("wind.fan_centre", w.fan_centre, MAX_TIME, "s")?;
        within(
            "wind.fan_half_width",
            w.fan_half_width,
            MIN_POSITIVE_TIME,
            MAX_TIME,
            "s",
        )?;
        // σ_u / V: 10 is a gust ten times the mean wind at one σ.
        at_most(
            "wind.turbulence_intensity",
            w.turbulence_intensity,
            10.0,
            "(σ_u / V)",
        )?;
        // Wind::dryden samples the gusts every 10 ms of the run.
        let samples = self.duration / 0.01;
        if w.turbulence_intensity > 0.0 && w.side != WindSide::None && samples > MAX_TABLE_SAMPLES {
            return Err(SimError::invalid(
                "wind.turbulence_intensity",
                format!(
                    "turbulence over duration = {} s needs {samples:.3e} samples (one per 10 ms); at most {MAX_TABLE_SAMPLES:.0e}: shorten the run or set turbulence_intensity = 0",
                    self.duration
                ),
            ));
        }
        within(
            "wind.turbulence_length",
            w.turbulence_length,
            MIN_POSITIVE_LENGTH,
            1e6,
            "m",
        )?;
        magnitude_at_most(
            "wind.gust_amplitude",
            w.gust_amplitude,
            MAX_WIND_SPEED,
            "m/s",
        )?;
        at_most("wind.gust_start", w.gust_start, MAX_TIME, "s")?;
        within(
            "wind.gust_duration",
            w.gust_duration,
            MIN_POSITIVE_TIME,
            MAX_TIME,
            "s",
        )?;
        if w.gust_amplitude != 0.0 && w.side == WindSide::None {
            return Err(SimError::invalid(
                "wind.side",
                "a gust (wind.gust_amplitude ≠ 0) needs a side, tail or head",
            ));
        }
        let half_rho_a = 0.5 * w.air_density * w.area;
        let speed = match (w.force, w.speed) {
            (Some(_), Some(_)) => {
                return Err(SimError::invalid(
                    "wind",
                    "give either `force` (N) or `speed` (m/s), not both (a --set cannot remove the file's key: edit a copy of the file without it)",
                ))
            }
            (Some(fw), None) => {
                at_most("wind.force", fw, MAX_WIND_FORCE, "N")?;
                (fw / half_rho_a).sqrt()
            }
            (None, Some(v)) => {
                at_most("wind.speed", v, MAX_WIND_SPEED, "m/s")?;
                v
            }
            (None, None) => {
                if w.side != WindSide::None {
                    return Err(SimError::invalid(
                        "wind",
                        "a tail or head wind needs `force` (N) or `speed` (m/s)",
                    ));
                }
                0.0
            }
        };
        let sign = match w.side {
            WindSide::None => 0.0,
            WindSide::Tail => 1.0,
            WindSide::Head => -1.0,
        };
        let wind = Wind {
            sign,
            shape: match w.profile {
                WindProfile::Window => WindShape::Window {
                    start: w.start,
                    duration: w.duration,
                    edge: w.edge,
                },
                WindProfile::Fan => WindShape::Fan {
                    centre: w.fan_centre,
                    half_width: w.fan_half_width,
                },
            },
            speed,
            drag: half_rho_a * w.force_factor,
            turbulence: if sign != 0.0 {
                Wind::dryden(
                    self.seed,
                    self.duration,
                    speed,
                    w.turbulence_intensity,
                    w.turbulence_length,
                )
            } else {
                None
            },
            height_above_box: w.height_above_box,
            gust: if w.gust_amplitude != 0.0 {
                Some((w.gust_amplitude, w.gust_start, w.gust_duration))
            } else {
                None
            },
        };
        // sensor
        let s = &self.sensor;
        sensor_angle("sensor.noise_std", s.noise_std, false)?;
        sensor_angle("sensor.bias", s.bias, true)?;
        sensor_angle("sensor.quantisation", s.quantisation, false)?;
        if s.quantisation > 0.0 && s.quantisation < MIN_SENSOR_QUANTISATION {
            return Err(SimError::invalid(
                "sensor.quantisation",
                format!(
                    "{} rad is finer than any angle sensor: give 0 (no quantisation) or at least {} rad (a 2³²-count encoder resolves 1.5e-9 rad)",
                    num(s.quantisation),
                    num(MIN_SENSOR_QUANTISATION)
                ),
            ));
        }
        nonneg("sensor.latency", s.latency)?;
        at_most("sensor.rate_filter_time", s.rate_filter_time, MAX_TIME, "s")?;
        let lat = s.latency / period;
        // The delay line holds one β per control period of latency.
        if s.latency > self.duration || lat.round() > MAX_LATENCY_PERIODS {
            return Err(SimError::invalid(
                "sensor.latency",
                format!(
                    "{} s must not exceed the run (duration = {} s) nor {MAX_LATENCY_PERIODS:.0e} control periods ({} s at {} Hz); is the value in ms?",
                    num(s.latency),
                    self.duration,
                    MAX_LATENCY_PERIODS * period,
                    ig.control_rate
                ),
            ));
        }
        if (lat - lat.round()).abs() > 1e-6 {
            return Err(SimError::invalid(
                "sensor.latency",
                format!(
                    "{} s is not a whole number of control periods ({} s)",
                    s.latency, period
                ),
            ));
        }
        // servo
        let sv = &self.servo;
        at_most(
            "servo.time_constant",
            sv.time_constant,
            MAX_SERVO_TIME_CONSTANT,
            "s (a first-order lag that slow is no servo)",
        )?;
        positive("servo.max_speed", sv.max_speed)?;
        // (1e-320 rad/s let the controller command a joint that cannot move, silently.)
        check(
            "servo.max_speed",
            sv.max_speed,
            (1e-6..=1e3).contains(&sv.max_speed),
            "must lie within 1e-6 … 1000 rad/s (a joint that slow cannot move the box; the paper's limit is 1 rad/s)",
        )?;
        check("servo.min_angle", sv.min_angle, true, "must be finite")?;
        check(
            "servo.max_angle",
            sv.max_angle,
            sv.max_angle > sv.min_angle,
            &format!(
                "must be finite and above servo.min_angle = {}",
                num(sv.min_angle)
            ),
        )?;
        // The servo's stops lie within the joint's range: beyond it the forearm was driven
        // to poses the robot cannot take (5.7e301° with servo.max_angle = 1e308).
        let deg = 180.0 / core::f64::consts::PI;
        for (field, v, ok, limit) in [
            (
                "servo.min_angle",
                sv.min_angle,
                sv.min_angle >= robot.forearm_pitch_min - 1e-9,
                robot.forearm_pitch_min,
            ),
            (
                "servo.max_angle",
                sv.max_angle,
                sv.max_angle <= robot.forearm_pitch_max + 1e-9,
                robot.forearm_pitch_max,
            ),
        ] {
            if !ok {
                return Err(SimError::invalid(
                    field,
                    format!(
                        "{} rad ({}°) is beyond the robot's forearm pitch range {:.4}…{:.4} rad ({:.1}…{:.1}°): a servo stop must lie within the joint's range (here {:.4} rad); the scenario's stops default to ±60° (±1.0472 rad), so a robot with a narrower range needs [servo] min_angle and max_angle set within it",
                        crate::readable_number(v, Some(4)),
                        crate::readable_number(v * deg, Some(2)),
                        robot.forearm_pitch_min,
                        robot.forearm_pitch_max,
                        robot.forearm_pitch_min * deg,
                        robot.forearm_pitch_max * deg,
                        limit
                    ),
                ));
            }
        }
        if !(sv.min_angle..=sv.max_angle).contains(&self.plan.forearm_pitch) {
            return Err(SimError::invalid(
                "plan.forearm_pitch",
                "must lie within servo.min_angle..servo.max_angle",
            ));
        }
        Ok(Model {
            coeffs: SwingCoefficients::new(&robot),
            robot,
            rear_plan,
            initial_forearm_pitch: self.plan.forearm_pitch,
            initial_body_tilt: self.swing.initial_body_tilt,
            friction,
            damping: self.swing.damping,
            wind,
            servo: Servo {
                time_constant: sv.time_constant,
                max_speed: sv.max_speed,
                min_angle: sv.min_angle,
                max_angle: sv.max_angle,
            },
            sensor: Sensor {
                noise_std: s.noise_std,
                bias: s.bias,
                quantisation: s.quantisation,
                latency_periods: lat.round() as usize,
                rate_filter_time: s.rate_filter_time,
            },
            control_period: period,
            substeps: ig.substeps,
            periods: periods as usize,
            start_time: 0.0,
            seed: self.seed,
            schedule: Default::default(),
            breaks: {
                let mut b = vec![];
                if w.profile == WindProfile::Window && w.edge == 0.0 && sign != 0.0 {
                    b.push(w.start);
                    b.push(w.start + w.duration);
                }
                b
            },
        })
    }
}

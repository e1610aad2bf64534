use antisway_control::config::*;
use antisway_sim::{builtin, run, Scenario};
fn main() {
    let kinds: Vec<String> = std::env::var("KINDS")
        .unwrap_or("none,pid,fuzzy-pid,feedforward-fuzzy-pid,adrc".into())
        .split(',')
        .map(String::from)
        .collect();
    let only = std::env::var("SCEN").ok();
    for (name, text) in builtin::SCENARIOS {
        if let Some(o) = &only {
            if !name.contains(o.as_str()) {
                continue;
            }
        }
        let s = Scenario::from_toml_str(text).unwrap();
        let model = s.build().unwrap();
        for k in &kinds {
            let mut c = ControllerConfig::of_kind(ControllerKind::from_name(k).unwrap());
            if let Ok(v) = std::env::var("SPEED_SCALE") {
                c.pid.speed_scale = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("RULES") {
                c.fuzzy.rules = v;
            }
            if let Ok(v) = std::env::var("NONNEG") {
                c.fuzzy.nonnegative_gains = Some(v == "1");
            }
            if let Ok(v) = std::env::var("WOFF") {
                c.feedforward.observer_bandwidth = v.parse().unwrap();
            }

            if let Ok(v) = std::env::var("WC") {
                c.adrc.controller_bandwidth = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("WO") {
                c.adrc.observer_bandwidth = v.parse().unwrap();
            }
            if let Ok(v) = std::env::var("TF") {
                c.pid.derivative_filter_time = v.parse().unwrap();
            }
            let mut ctl = build_for_robot(
                &c,
                model.joint_limits(),
                model.control_period,
                &model.robot,
                0.0,
                None,
            )
            .unwrap();
            let r = run(&model, ctl.as_mut(), std::env::var("TRACE").is_ok());
            let sm = r.summary;
            println!("{name:22} {k:22} peak {:8.3} @{:6.2} min {:8.3} max {:8.3} std {:7.3} th1 [{:.2},{:.2}] sat {} faults {}", sm.peak_offset_mm, sm.peak_time_s, sm.min_offset_mm, sm.max_offset_mm, sm.std_offset_mm, sm.forearm_pitch_min_deg, sm.forearm_pitch_max_deg, sm.counters.speed_saturations, sm.controller_faults);
            if let Some(tr) = r.trace {
                let t0: f64 = std::env::var("TRACE").unwrap().parse().unwrap();
                for s in tr
                    .iter()
                    .filter(|s| s.time >= t0 && s.time < t0 + 0.5)
                    .step_by(10)
                {
                    println!(
                        "  t {:.3} δ {:9.4} mm θ1 {:8.4}° ω {:9.5} F {:.1} M {:.3} c {}",
                        s.time,
                        s.body_offset * 1e3,
                        s.forearm_pitch.to_degrees(),
                        s.forearm_speed_command,
                        s.wind_force,
                        s.friction_torque,
                        s.contact
                    );
                }
            }
        }
    }
}

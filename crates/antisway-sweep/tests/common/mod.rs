//! What the simulator-backed test files of antisway-sweep share.
use antisway_sim::{builtin, Scenario};

/// The paper's calm scenario with the crossing compressed into 8 s, so that tests stay fast.
pub fn short_base() -> Scenario {
    let mut s = Scenario::from_toml_str(builtin::scenario_text("paper-calm").unwrap()).unwrap();
    s.duration = 8.0;
    s.plan.rise_start = 0.5;
    s.plan.rise_end = 4.0;
    s.plan.return_end = 7.0;
    s.wind.start = 2.0;
    s.wind.duration = 3.0;
    s
}

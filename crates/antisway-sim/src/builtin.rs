//! The built-in scenarios (`scenarios/paper-*.toml` and `full-crossing.toml`, compiled in so that the binary can
//! run them from anywhere; the files in the repository are the same text).

/// (name, TOML text) of every built-in scenario.
pub const SCENARIOS: [(&str, &str); 6] = [
    (
        "paper-calm",
        include_str!("../../../scenarios/paper-calm.toml"),
    ),
    (
        "paper-tail",
        include_str!("../../../scenarios/paper-tail.toml"),
    ),
    (
        "paper-head",
        include_str!("../../../scenarios/paper-head.toml"),
    ),
    (
        "paper-prototype-calm",
        include_str!("../../../scenarios/paper-prototype-calm.toml"),
    ),
    (
        "paper-prototype-fans",
        include_str!("../../../scenarios/paper-prototype-fans.toml"),
    ),
    (
        "full-crossing",
        include_str!("../../../scenarios/full-crossing.toml"),
    ),
];

/// The text of a built-in scenario by name.
pub fn scenario_text(name: &str) -> Option<&'static str> {
    SCENARIOS.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

//! The cells of the paper's study: which scenario stands for which experiment.
use serde::Serialize;

/// Which of the paper's two studies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum Study {
    /// Section 5.2: the Adams/Simulink co-simulation.
    Simulation,
    /// Section 5.3: the laboratory prototype (friction varying along the line, fans).
    Prototype,
}

impl Study {
    pub fn name(self) -> &'static str {
        match self {
            Study::Simulation => "simulation",
            Study::Prototype => "prototype",
        }
    }
}

/// The wind of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "kebab-case")]
pub enum WindCase {
    None,
    /// 10 N from 15 s to 25 s in the sense of the sway.
    Tail,
    /// 10 N from 15 s to 25 s against the sway.
    Head,
    /// The prototype's fans: V ≈ 10 m/s on A = 0.168 m² → ≈ 10.29 N (Eq. 12).
    Fans,
}

impl WindCase {
    pub fn name(self) -> &'static str {
        match self {
            WindCase::None => "none",
            WindCase::Tail => "tail",
            WindCase::Head => "head",
            WindCase::Fans => "fans",
        }
    }
}

/// One cell: a study, a wind, and the built-in scenario that simulates it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Case {
    pub study: Study,
    pub wind: WindCase,
    /// Name of the built-in scenario (`scenarios/<name>.toml`).
    pub scenario: &'static str,
}

/// The paper's cells, in the order of its sections: 5.2 (none, tail, head), 5.3 (none, fans).
pub const PAPER_CASES: [Case; 5] = [
    Case {
        study: Study::Simulation,
        wind: WindCase::None,
        scenario: "paper-calm",
    },
    Case {
        study: Study::Simulation,
        wind: WindCase::Tail,
        scenario: "paper-tail",
    },
    Case {
        study: Study::Simulation,
        wind: WindCase::Head,
        scenario: "paper-head",
    },
    Case {
        study: Study::Prototype,
        wind: WindCase::None,
        scenario: "paper-prototype-calm",
    },
    Case {
        study: Study::Prototype,
        wind: WindCase::Fans,
        scenario: "paper-prototype-fans",
    },
];

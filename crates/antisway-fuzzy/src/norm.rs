//! T-norms (conjunction, implication) and S-norms (disjunction, aggregation).
//!
//! Names and formulas follow fuzzylite; MATLAB's `min`, `prod`, `max`, `probor`, `sum`
//! map to `Minimum`, `AlgebraicProduct`, `Maximum`, `AlgebraicSum`, `UnboundedSum`.

/// Triangular norm: fuzzy AND, and the implication that shapes a consequent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TNorm {
    Minimum,
    AlgebraicProduct,
    BoundedDifference,
    DrasticProduct,
    EinsteinProduct,
    HamacherProduct,
    NilpotentMinimum,
}

/// Triangular conorm: fuzzy OR, and the aggregation of implied consequents.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SNorm {
    Maximum,
    AlgebraicSum,
    BoundedSum,
    NormalizedSum,
    DrasticSum,
    EinsteinSum,
    HamacherSum,
    NilpotentMaximum,
    /// a + b without the cap at 1 (MATLAB's `sum` aggregation; not a true S-norm).
    UnboundedSum,
}

impl TNorm {
    pub const ALL: [TNorm; 7] = [
        TNorm::Minimum,
        TNorm::AlgebraicProduct,
        TNorm::BoundedDifference,
        TNorm::DrasticProduct,
        TNorm::EinsteinProduct,
        TNorm::HamacherProduct,
        TNorm::NilpotentMinimum,
    ];

    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            TNorm::Minimum => {
                if a < b {
                    a
                } else {
                    b
                }
            }
            TNorm::AlgebraicProduct => a * b,
            TNorm::BoundedDifference => {
                let v = a + b - 1.0;
                if v > 0.0 {
                    v
                } else {
                    0.0
                }
            }
            TNorm::DrasticProduct => {
                if a == 1.0 {
                    b
                } else if b == 1.0 {
                    a
                } else {
                    0.0
                }
            }
            TNorm::EinsteinProduct => (a * b) / (2.0 - (a + b - a * b)),
            TNorm::HamacherProduct => {
                let d = a + b - a * b;
                if d == 0.0 {
                    0.0
                } else {
                    (a * b) / d
                }
            }
            TNorm::NilpotentMinimum => {
                if a + b > 1.0 {
                    a.min(b)
                } else {
                    0.0
                }
            }
        }
    }

    /// fuzzylite's class name.
    pub fn name(self) -> &'static str {
        match self {
            TNorm::Minimum => "Minimum",
            TNorm::AlgebraicProduct => "AlgebraicProduct",
            TNorm::BoundedDifference => "BoundedDifference",
            TNorm::DrasticProduct => "DrasticProduct",
            TNorm::EinsteinProduct => "EinsteinProduct",
            TNorm::HamacherProduct => "HamacherProduct",
            TNorm::NilpotentMinimum => "NilpotentMinimum",
        }
    }

    pub fn from_name(name: &str) -> Option<TNorm> {
        TNorm::ALL.into_iter().find(|t| t.name() == name)
    }
}

impl SNorm {
    pub const ALL: [SNorm; 9] = [
        SNorm::Maximum,
        SNorm::AlgebraicSum,
        SNorm::BoundedSum,
        SNorm::NormalizedSum,
        SNorm::DrasticSum,
        SNorm::EinsteinSum,
        SNorm::HamacherSum,
        SNorm::NilpotentMaximum,
        SNorm::UnboundedSum,
    ];

    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            SNorm::Maximum => {
                if a > b {
                    a
                } else {
                    b
                }
            }
            SNorm::AlgebraicSum => a + b - a * b,
            SNorm::BoundedSum => {
                let v = a + b;
                if v < 1.0 {
                    v
                } else {
                    1.0
                }
            }
            SNorm::NormalizedSum => {
                let v = a + b;
                v / v.max(1.0)
            }
            SNorm::DrasticSum => {
                if a == 0.0 {
                    b
                } else if b == 0.0 {
                    a
                } else {
                    1.0
                }
            }
            SNorm::EinsteinSum => (a + b) / (1.0 + a * b),
            SNorm::HamacherSum => {
                let d = 1.0 - a * b;
                if d == 0.0 {
                    1.0
                } else {
                    (a + b - 2.0 * a * b) / d
                }
            }
            SNorm::NilpotentMaximum => {
                if a + b < 1.0 {
                    a.max(b)
                } else {
                    1.0
                }
            }
            SNorm::UnboundedSum => a + b,
        }
    }

    /// fuzzylite's class name.
    pub fn name(self) -> &'static str {
        match self {
            SNorm::Maximum => "Maximum",
            SNorm::AlgebraicSum => "AlgebraicSum",
            SNorm::BoundedSum => "BoundedSum",
            SNorm::NormalizedSum => "NormalizedSum",
            SNorm::DrasticSum => "DrasticSum",
            SNorm::EinsteinSum => "EinsteinSum",
            SNorm::HamacherSum => "HamacherSum",
            SNorm::NilpotentMaximum => "NilpotentMaximum",
            SNorm::UnboundedSum => "UnboundedSum",
        }
    }

    pub fn from_name(name: &str) -> Option<SNorm> {
        SNorm::ALL.into_iter().find(|s| s.name() == name)
    }
}

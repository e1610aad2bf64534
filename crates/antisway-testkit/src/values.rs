//! The values a field is set to, and the numbers a TOML leaf holds.

use std::fmt;

/// A TOML leaf's number: a float, or a whole number (a file may write `12` for 12.0, and an
/// integer field takes only whole numbers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Number {
    Float(f64),
    Int(i64),
}

impl Number {
    /// The number `v` holds, if it is one.
    pub fn of(v: &toml::Value) -> Option<Number> {
        match v {
            toml::Value::Float(f) => Some(Number::Float(*f)),
            toml::Value::Integer(i) => Some(Number::Int(*i)),
            _ => None,
        }
    }

    pub fn to_toml(self) -> toml::Value {
        match self {
            Number::Float(f) => toml::Value::Float(f),
            Number::Int(i) => toml::Value::Integer(i),
        }
    }

    /// The value as the code under test sees it once read (a whole number as a float).
    pub fn as_f64(self) -> f64 {
        match self {
            Number::Float(f) => f,
            Number::Int(i) => i as f64,
        }
    }

    /// Whether `v` holds this very number: the same kind, a float bit for bit (NaN as NaN).
    pub fn is_held_by(self, v: &toml::Value) -> bool {
        match (self, v) {
            (Number::Float(a), toml::Value::Float(b)) => {
                a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
            }
            (Number::Int(a), toml::Value::Integer(b)) => a == *b,
            _ => false,
        }
    }
}

/// Floats in e-notation, so that 1e300 stays readable in a report.
impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Number::Float(v) => write!(f, "{v:e}"),
            Number::Int(v) => write!(f, "{v}"),
        }
    }
}

/// The nasty floats every numeric field meets: signed zeros, the smallest subnormal, huge
/// and tiny magnitudes of both signs, NaN and ±∞.
pub const NASTY_FLOATS: [f64; 10] = [
    -1.0,
    0.0,
    -0.0,
    5e-324,
    1e-300,
    1e300,
    -1e300,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// f64's own edges: its largest magnitude of both signs and its smallest normal.
pub const F64_EDGES: [f64; 3] = [f64::MAX, -f64::MAX, f64::MIN_POSITIVE];

/// Whole numbers at i64's edges, with 0 and −1 (a count or a seed meets them).
pub const NASTY_WHOLE_NUMBERS: [i64; 4] = [0, -1, 1 << 62, i64::MIN];

/// A field's own value a million times too large and too small (a unit slip).
pub fn scaled(original: f64) -> [f64; 2] {
    [original * 1e6, original * 1e-6]
}

/// The robot's and the controllers' list for a leaf holding `original`: [`NASTY_FLOATS`],
/// the original [`scaled`], [`F64_EDGES`], then [`NASTY_WHOLE_NUMBERS`] for every leaf (a
/// float field reads `12` as 12.0) and, for a whole-number leaf, its own value scaled
/// (saturating, as a whole number).
pub fn nasty_values(original: Number) -> Vec<Number> {
    let mut v: Vec<Number> = NASTY_FLOATS
        .into_iter()
        .chain(scaled(original.as_f64()))
        .chain(F64_EDGES)
        .map(Number::Float)
        .collect();
    v.extend(NASTY_WHOLE_NUMBERS.map(Number::Int));
    if let Number::Int(i) = original {
        v.extend([i.saturating_mul(1_000_000), i / 1_000_000].map(Number::Int));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_whole_number_leaf_meets_its_own_value_scaled_as_a_whole_number() {
        assert_eq!(nasty_values(Number::Float(2.0)).len(), 19);
        let v = nasty_values(Number::Int(i64::MAX / 2));
        assert_eq!(v.len(), 21);
        assert_eq!(v[19], Number::Int(i64::MAX));
        assert_eq!(v[20], Number::Int(i64::MAX / 2 / 1_000_000));
    }

    #[test]
    fn nan_is_held_by_nan_and_a_float_is_not_held_by_a_whole_number() {
        assert!(Number::Float(f64::NAN).is_held_by(&toml::Value::Float(f64::NAN)));
        assert!(!Number::Float(0.0).is_held_by(&toml::Value::Float(-0.0)));
        assert!(!Number::Float(1.0).is_held_by(&toml::Value::Integer(1)));
        assert_eq!(Number::Float(1e300).to_string(), "1e300");
        assert_eq!(Number::Int(-1).to_string(), "-1");
    }
}

/// The cases (indices into `cases`, each a field's key and the value it was set to) whose
/// value, positive and at most 1e-300, was accepted by a field that refuses 0: a value that
/// is 0 in all but name, so a missing floor (it acts as the refused 0, or overflows a
/// quotient). `refused(i)` and `accepted(i)` say how case i ended.
pub fn missing_floors<K: Ord>(
    cases: &[(K, Number)],
    refused: impl Fn(usize) -> bool,
    accepted: impl Fn(usize) -> bool,
) -> Vec<usize> {
    let zero_refused: std::collections::BTreeSet<&K> = cases
        .iter()
        .enumerate()
        .filter(|(i, (_, v))| {
            matches!(v, Number::Float(x) if *x == 0.0 && x.is_sign_positive()) && refused(*i)
        })
        .map(|(_, (k, _))| k)
        .collect();
    cases
        .iter()
        .enumerate()
        .filter(|(i, (k, v))| {
            matches!(v, Number::Float(x) if *x > 0.0 && *x <= 1e-300)
                && accepted(*i)
                && zero_refused.contains(k)
        })
        .map(|(i, _)| i)
        .collect()
}

#[cfg(test)]
mod floor_tests {
    use super::*;

    #[test]
    fn a_tiny_value_taken_where_zero_is_refused_is_a_missing_floor() {
        let cases = [
            ("a", Number::Float(0.0)),
            ("a", Number::Float(5e-324)),
            ("b", Number::Float(0.0)),
            ("b", Number::Float(1e-300)),
            ("a", Number::Float(1e-3)),
        ];
        // `a` refuses 0 and takes 5e-324 (and 1e-3, a real value); `b` takes 0.
        let refused = |i: usize| i == 0;
        let accepted = |i: usize| i != 0;
        assert_eq!(missing_floors(&cases, refused, accepted), vec![1]);
    }
}

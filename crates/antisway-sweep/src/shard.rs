//! `--shard K/N`: the K-th of N contiguous slices of a sweep's sample indices.

use std::ops::Range;
use std::str::FromStr;

use crate::error::SpecError;

/// Slice K (1-based) of N.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Sample indices of this shard among `samples`: contiguous, and the N shards cover
    /// 0..samples exactly once (sizes differ by at most one).
    pub fn range(&self, samples: u64) -> Range<u64> {
        let bound =
            |k: u64| ((u128::from(k) * u128::from(samples)) / u128::from(self.count)) as u64;
        bound(self.index - 1)..bound(self.index)
    }
}

/// Most slices a sweep may be cut into.
pub const MAX_SHARDS: u64 = 100_000;

impl FromStr for Shard {
    type Err = SpecError;

    fn from_str(s: &str) -> Result<Shard, SpecError> {
        let err = |m: &str| SpecError::Shard {
            given: s.to_string(),
            message: m.to_string(),
        };
        const FORM: &str = "write it as K/N, e.g. 2/8 for the second of eight slices";
        let (k, n) = s.split_once('/').ok_or_else(|| err(FORM))?;
        if n.contains('/') {
            return Err(err(FORM));
        }
        let whole = |t: &str, what: &str| -> Result<u64, SpecError> {
            let t = t.trim();
            t.parse().map_err(|_| {
                if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) {
                    err(&format!("{what} is too large (at most {MAX_SHARDS})"))
                } else {
                    err(&format!("{what} must be a whole number"))
                }
            })
        };
        let (k, n) = (whole(k, "K")?, whole(n, "N")?);
        // (A shard of 1/18446744073709551615 ran, and merging it listed — or tried to — every
        // missing slice: 16 MB of message, or an aborted allocation.)
        if n > MAX_SHARDS {
            return Err(err(&format!(
                "N = {n} slices is more than {MAX_SHARDS}; a batch scheduler's array is far smaller"
            )));
        }
        if n == 0 {
            return Err(err("N must be at least 1"));
        }
        if k == 0 {
            return Err(err("K counts from 1 (1/N is the first slice)"));
        }
        if k > n {
            return Err(err("K must not exceed N"));
        }
        Ok(Shard { index: k, count: n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_index_once() {
        for samples in [0u64, 1, 7, 10, 100] {
            for count in 1..=12u64 {
                let mut next = 0;
                for index in 1..=count {
                    let r = Shard { index, count }.range(samples);
                    assert_eq!(r.start, next);
                    next = r.end;
                }
                assert_eq!(next, samples);
            }
        }
    }

    #[test]
    fn bad_shards_are_refused_with_a_reason() {
        for (s, what) in [
            ("0/3", "counts from 1"),
            ("4/3", "must not exceed"),
            ("1/0", "at least 1"),
            ("2", "K/N"),
            ("a/3", "whole"),
            ("1/3/5", "K/N"),
            // (u64::MAX ran, and its merge listed every missing slice.)
            ("1/18446744073709551615", "more than 100000"),
            ("1/18446744073709551616", "N is too large"),
        ] {
            let e = s.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(what), "{s}: {e}");
        }
        assert_eq!("2/3".parse::<Shard>(), Ok(Shard { index: 2, count: 3 }));
    }
}

//! Tuning (written next).

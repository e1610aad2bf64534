//! Test support for the workspace's "field chaos" tests — a dev-dependency only, never a
//! normal one (the model and controller crates build `no_std` for the robot's board; this
//! crate needs std and `toml`).
//!
//! A field-chaos test takes a shipped TOML file (the robot file, a controller file, a
//! scenario), sets each numeric field in turn to each of a list of nasty values, and checks
//! that the crate under test either refuses the edited file by name or accepts it and stays
//! finite. What a pass means is each test's own (a robot's statics, a controller's commands,
//! a scenario's runs); the machinery around it is the same for all and lives here:
//!
//! - [`numeric_leaves`] enumerates a document's numeric leaves, each with its [`LeafPath`]
//!   (table keys and array indices from the top);
//! - [`NASTY_FLOATS`], [`F64_EDGES`], [`NASTY_WHOLE_NUMBERS`], [`scaled`] and
//!   [`nasty_values`] are the values set there, as [`Number`]s;
//! - [`edits`] sets one leaf to one value and writes the document back out, checking that
//!   the text holds the value bit for bit (else the case would test something else);
//! - [`refusal_fault`] says what is wrong with a refusal's message (the field not named, an
//!   unreadable number, a NaN the file does not hold);
//! - [`run_cases`] runs every case under `catch_unwind` on worker threads with a time limit,
//!   and [`Findings`] collects what went wrong for one failure message at the end.
//!
//! The docs-quote tests use [`Doc`]: a doc checked to say the numbers the code computes now
//! (formatted at the doc's precision), so that a result that moves cannot leave a doc stale.

mod docs;
mod leaves;
mod messages;
mod run;
mod values;

pub use docs::{grouped, power_of_ten, superscript, with_minus_signs, workspace_root, Doc};
pub use leaves::{edits, leaf_at, numeric_leaves, set_leaf, Edit, Leaf, LeafPath, Step};
pub use messages::{longest_digits, refusal_fault, MAX_DIGITS};
pub use run::{run_cases, Ending, Findings, Run};
pub use values::{
    missing_floors, nasty_values, scaled, Number, F64_EDGES, NASTY_FLOATS, NASTY_WHOLE_NUMBERS,
};

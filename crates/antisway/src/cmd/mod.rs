//! One module per subcommand: argument parsing and output formatting only.
pub mod analyze;
pub mod board_sim;
pub mod calibrate;
pub mod compare;
pub mod controller_ref;
pub mod fis;
pub mod hil;
pub mod mjcf;
pub mod optimize;
pub mod pil;
pub mod reproduce;
pub mod robot;
pub mod scan;
pub mod simulate;
pub mod statics;
pub mod sweep;
pub mod tune;

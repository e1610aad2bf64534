//! One module per subcommand: argument parsing and output formatting only.
pub mod reproduce;
pub mod simulate;
pub mod calibrate;
pub mod tune;
pub mod statics;
pub mod robot;
pub mod fis;
pub mod board_sim;
pub mod hil;
pub mod sweep;
pub mod optimize;

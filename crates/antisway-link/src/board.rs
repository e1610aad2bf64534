//! (board: being written)

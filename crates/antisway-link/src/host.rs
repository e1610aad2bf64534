//! (host: being written)

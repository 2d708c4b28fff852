//! exp-store's integration tests.

// The whole binary is tests: helpers unwrap like the tests do (clippy.toml allows it only
// inside `#[test]` functions).
#![allow(clippy::unwrap_used)]

mod common;
mod crash;
mod fuzz;
mod import;
mod library;
mod python;

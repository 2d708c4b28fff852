//! exp-store's integration tests.

mod common;
mod fuzz;
mod import;
mod library;
mod python;

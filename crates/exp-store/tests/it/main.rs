//! exp-store's integration tests.

mod common;
mod import;

//! exp-cli end-to-end tests: one binary, a module per command.
#![allow(clippy::unwrap_used)] // test helpers outside #[test] functions unwrap too

mod plan;
mod run;
mod store;

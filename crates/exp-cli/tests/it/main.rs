//! exp-cli end-to-end tests: one binary, a module per command.

mod plan;
mod run;
mod store;

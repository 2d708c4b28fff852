//! exp-rrt integration tests: one binary, one module per part.

// Test helpers outside `#[test]` functions may unwrap too.
#![allow(clippy::unwrap_used)]

mod collision;
mod common;
mod index;
mod maps;
mod planner;
mod rrt;
mod transit;

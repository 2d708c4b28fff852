//! exp-rrt integration tests: one binary, one module per part.

mod collision;
mod common;
mod index;
mod maps;
mod planner;
mod rrt;
mod transit;

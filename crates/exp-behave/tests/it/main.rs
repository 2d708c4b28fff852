//! exp-behave integration tests, over a small deterministic toy world.
#![allow(clippy::unwrap_used, missing_docs)]

mod control;
mod execute;
mod explore;
mod toy;

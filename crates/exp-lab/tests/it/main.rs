//! exp-lab end-to-end tests: learn, plan and execute in the simulator.
#![allow(clippy::unwrap_used, missing_docs)]

//! # exp-rrt
//!
//! A generic RRT with pluggable extenders, and the Exp-RRT push planner.
//! Not implemented yet: this crate is a compiling skeleton that issue #5 fills.

//! # exp-store
//!
//! Experience libraries as MCAP files, and conversion of recorded logs into them.
//! Not implemented yet: this crate is a compiling skeleton that issue #4 fills.

//! # exp-sim
//!
//! A planar caster-dynamics simulator: one implementation of [`exp_core::World`].
//! Not implemented yet: this crate is a compiling skeleton that issue #3 fills.

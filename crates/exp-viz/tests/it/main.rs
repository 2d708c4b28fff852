//! Integration tests of exp-viz.

mod chart;

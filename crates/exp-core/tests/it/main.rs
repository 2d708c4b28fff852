//! exp-core's integration tests: the laws its types must obey.

mod frames;
mod sequences;
mod similarity;
mod uncertainty;

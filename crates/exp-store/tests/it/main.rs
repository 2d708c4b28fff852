//! exp-store integration tests.

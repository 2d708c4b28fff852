//! exp-cli end-to-end tests: one binary, a module per command.
#![allow(clippy::unwrap_used)] // test helpers outside #[test] functions unwrap too

mod plan;
mod run;
mod store;

/// Asserts that a command succeeded, showing its stderr if not.
pub(crate) fn assert_success(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Asserts that a command succeeded (showing its stderr if not) and parses its JSON stdout.
pub(crate) fn success_json(out: &std::process::Output) -> serde_json::Value {
    assert_success(out);
    serde_json::from_slice(&out.stdout).expect("the command prints JSON")
}

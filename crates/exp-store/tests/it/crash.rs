//! A process killed (SIGKILL) while it saves leaves the old or the new library on disk.
//!
//! The child is this test binary running the ignored `child_saver` test, which saves two
//! libraries in turn forever; the parent kills it at random moments and loads the file.
//! (A kill does not lose the page cache the way a power cut does; the fault-injection unit
//! tests in `src/crash_tests.rs` cover the fsync steps.)

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use exp_core::rng::rng_from_seed;
use exp_store::{load_library, save_library};
use rand::RngExt as _;

use crate::common;

const CHILD_ENV: &str = "EXP_STORE_CRASH_CHILD";

fn libraries() -> (exp_core::Library, exp_core::Library) {
    (common::library(1500, 40, 1), common::library(1500, 40, 2))
}

/// Runs only as the child of `a_killed_saver_leaves_a_whole_library`.
#[test]
#[ignore = "the child process of a_killed_saver_leaves_a_whole_library"]
fn child_saver() {
    let Some(path) = std::env::var_os(CHILD_ENV) else {
        return;
    };
    let path = Path::new(&path);
    let (a, b) = libraries();
    loop {
        save_library(path, &a).unwrap();
        save_library(path, &b).unwrap();
    }
}

#[test]
fn a_killed_saver_leaves_a_whole_library() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lib.mcap");
    let (a, b) = libraries();
    save_library(&path, &a).unwrap();
    let mut rng = rng_from_seed(5);
    let exe = std::env::current_exe().unwrap();
    let (mut saw_a, mut saw_b) = (0, 0);
    for _ in 0..12 {
        let mut child = Command::new(&exe)
            .args(["crash::child_saver", "--exact", "--ignored", "--nocapture"])
            .env(CHILD_ENV, &path)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(rng.random_range(30..400)));
        child.kill().unwrap();
        child.wait().unwrap();
        let on_disk = load_library(&path).unwrap();
        if on_disk == a {
            saw_a += 1;
        } else if on_disk == b {
            saw_b += 1;
        } else {
            panic!("the library on disk is neither the old nor the new one");
        }
    }
    // Killed saves leave temporary files; none of them is the library.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| n == "lib.mcap" || n.starts_with(".lib.mcap.tmp-")),
        "{names:?}"
    );
    eprintln!("after 12 kills: {saw_a} times the first library, {saw_b} times the second");
}

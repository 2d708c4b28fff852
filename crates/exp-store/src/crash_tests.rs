//! Fault injection at every step of a save: the library on disk is always the old one or
//! the new one, never a torn file.

use std::io;

use exp_core::{Action, Experience, Footprint, Library, Provenance, Se2, Sequence, Welford};

use crate::atomic::{self, Hooks, Step};
use crate::{format, load_library, save_library};

/// Fails at the `n`-th step and, like a crash, leaves the temporary file behind.
struct CrashAt {
    n: usize,
    seen: usize,
    failed_at: Option<Step>,
}

impl Hooks for CrashAt {
    fn before(&mut self, step: Step) -> io::Result<()> {
        self.seen += 1;
        if self.seen == self.n {
            self.failed_at = Some(step);
            return Err(io::Error::other("injected crash"));
        }
        Ok(())
    }
    fn cleanup(&self) -> bool {
        false
    }
}

fn library(n: usize, samples: usize) -> Library {
    let mut lib = Library::new(
        "cart",
        Footprint::rectangle(0.8, 0.5).unwrap(),
        Footprint::circle(0.25).unwrap(),
    );
    for id in 0..n {
        let s: Vec<_> = (0..samples)
            .map(|k| {
                // Incompressible-looking values, so the file spans several write blocks.
                let r = |salt: usize| ((id * 7919 + k * 104_729 + salt) as f64).sin();
                exp_core::Sample {
                    robot_in_object: Se2::new_unchecked(-0.6 + 0.1 * r(1), 0.1 * r(2), r(3)),
                    action: Action::new(0.3 * r(4), 0.1 * r(5), 0.2 * r(6)).unwrap(),
                    object_in_stationary: Se2::new_unchecked(r(7), r(8), r(9)),
                }
            })
            .collect();
        let sequence = Sequence::new(0.1, s).unwrap();
        let mut outcome = Welford::new();
        outcome.push(&sequence.final_object_in_stationary());
        lib.experiences.push(Experience {
            id: id as u32,
            sequence,
            outcome,
            provenance: Provenance::SelfExploration {
                seed: id as u64,
                world: "test".into(),
            },
        });
    }
    lib
}

#[test]
fn a_crash_at_any_step_leaves_the_old_or_the_new_library() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lib.mcap");
    let old = library(3, 10);
    // Big enough to take several write blocks.
    let new = library(400, 60);
    let new_bytes = format::encode_library(&path, &new).unwrap();
    assert!(new_bytes.len() > 3 * 64 * 1024, "{}", new_bytes.len());

    let mut steps_seen = Vec::new();
    for n in 1.. {
        save_library(&path, &old).unwrap();
        let mut hooks = CrashAt {
            n,
            seen: 0,
            failed_at: None,
        };
        let result = atomic::write_atomic(&path, &new_bytes, &mut hooks);
        let Some(step) = hooks.failed_at else {
            // Every step passed: the save completed.
            result.unwrap();
            assert_eq!(load_library(&path).unwrap(), new);
            break;
        };
        assert!(result.is_err());
        steps_seen.push(step);
        let on_disk = load_library(&path).unwrap();
        match step {
            // The rename happened before the directory fsync failed: the new library is
            // in place (and a real crash here leaves either, both complete).
            Step::SyncDir => assert_eq!(on_disk, new, "crash before {step:?}"),
            _ => assert_eq!(on_disk, old, "crash before {step:?}"),
        }
    }
    assert!(steps_seen.contains(&Step::CreateTemp));
    assert!(
        steps_seen
            .iter()
            .filter(|s| matches!(s, Step::Write(_)))
            .count()
            >= 4
    );
    assert!(steps_seen.contains(&Step::SyncFile));
    assert!(steps_seen.contains(&Step::Rename));
    assert!(steps_seen.contains(&Step::SyncDir));
    // Crashed saves leave temporary files (as a real crash would); they never replace the
    // library and have names that cannot be mistaken for it.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "lib.mcap")
        .collect();
    assert!(
        leftovers.iter().all(|n| n.starts_with(".lib.mcap.tmp-")),
        "{leftovers:?}"
    );
}

#[test]
fn a_failed_save_cleans_up_its_temporary_file() {
    struct FailWrite;
    impl Hooks for FailWrite {
        fn before(&mut self, step: Step) -> io::Result<()> {
            if matches!(step, Step::Write(_)) {
                Err(io::Error::other("disk full"))
            } else {
                Ok(())
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lib.mcap");
    let bytes = format::encode_library(&path, &library(1, 3)).unwrap();
    let err = atomic::write_atomic(&path, &bytes, &mut FailWrite).unwrap_err();
    let text = exp_core::ErrorChain(&err).to_string();
    assert!(text.contains("disk full"), "{text}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

//! Nothing lost: a writer killed midway leaves the previous file whole. The test runs itself as the
//! writer (the ignored `slow_writer` below, in a child process), waits until the write is under way,
//! kills it, and reads the target.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const TARGET: &str = "SCENEWALK_ATOMIC_TARGET";
const CHUNK: usize = 1 << 16;
const CHUNKS: usize = 400;

/// The child: writes 25 MiB through `scenewalk::atomic`, slowly, so the parent can kill it midway.
#[test]
#[ignore = "run by killing_a_writer_midway_keeps_the_previous_file, in a child process"]
fn slow_writer() {
    let target = PathBuf::from(std::env::var(TARGET).expect("run by the parent test"));
    scenewalk::atomic::write_with(&target, |w| {
        for _ in 0..CHUNKS {
            w.write_all(&[b'n'; CHUNK])?;
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(())
    })
    .expect("write");
}

fn part_files(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".part"))
        .count()
}

fn writer(target: &Path) -> std::process::Child {
    Command::new(std::env::current_exe().unwrap())
        .args(["--ignored", "--exact", "slow_writer", "--nocapture"])
        .env(TARGET, target)
        .spawn()
        .expect("spawn the writer")
}

#[test]
fn killing_a_writer_midway_keeps_the_previous_file() {
    let dir = std::env::temp_dir().join(format!("scenewalk-atomic-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let target = dir.join("take.glb");
    std::fs::write(&target, b"the previous take").unwrap();

    for round in 0..3 {
        let mut child = writer(&target);
        let t0 = Instant::now();
        while part_files(&dir) == 0 {
            assert!(t0.elapsed() < Duration::from_secs(60), "the writer never started");
            std::thread::sleep(Duration::from_millis(5));
        }
        // Midway: at least one chunk out, well before the last.
        std::thread::sleep(Duration::from_millis(50 + 100 * round));
        child.kill().unwrap();
        child.wait().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"the previous take", "round {round}");
    }

    let status = writer(&target).wait().unwrap();
    assert!(status.success());
    let written = std::fs::read(&target).unwrap();
    assert_eq!(written.len(), CHUNK * CHUNKS);
    assert!(written.iter().all(|&b| b == b'n'));
    std::fs::remove_dir_all(&dir).unwrap();
}

//! `cppo train` with stderr not a terminal (a log file, a pipe): progress reaches the log as
//! plain lines instead of a bar drawn nowhere.

mod common;

use common::{cppo, scratch, text, TINY_RUN};

fn progress_lines(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.starts_with("tiny seed 1: "))
        .collect()
}

#[test]
fn progress_reaches_a_piped_stderr_as_plain_lines() {
    let dir = scratch("progress-lines");
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, TINY_RUN.replace("episodes = 1", "episodes = 4")).unwrap();
    let run = dir.join("run");
    let out = cppo(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "stderr: {stderr}");
    let lines = progress_lines(&stderr);
    // One at the first update and one at the end, however fast the run.
    assert!(lines.len() >= 2, "no progress lines in: {stderr}");
    for l in &lines {
        for part in ["/4 episodes (", "| stage 1/1 |", " decisions/s |", "| ETA "] {
            assert!(l.contains(part), "{part:?} missing in {l:?}");
        }
        assert!(!l.contains('\r') && !l.contains('\x1b'), "{l:?}");
    }
    let last = lines.last().unwrap();
    assert!(
        last.contains("ETA 0s"),
        "the last line is not the end: {last}"
    );

    // --quiet still means nothing on stderr.
    let quiet_run = dir.join("quiet");
    let out = cppo(&[
        "train",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        quiet_run.to_str().unwrap(),
        "--quiet",
    ]);
    let stderr = text(&out.stderr);
    assert!(out.status.success(), "stderr: {stderr}");
    assert!(progress_lines(&stderr).is_empty(), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

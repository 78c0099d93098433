//! Class 2: a folder walk (`report DIR`, `plot DIR`) does not follow links into folders it has
//! seen: a tree with a link to itself and to its parent is walked once, and ends.

use std::time::{Duration, Instant};

use super::*;

/// Run the binary; kill it if it has not ended after `limit` (a walk that loops runs until
/// killed). Returns the output, or `None` if it had to be killed.
fn run_guarded(args: &[&str], limit: Duration) -> Option<Output> {
    let mut child = bin()
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("binary runs");
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if child.try_wait().expect("wait").is_some() {
            return Some(child.wait_with_output().expect("output"));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

#[test]
#[cfg(unix)]
fn walks_do_not_follow_link_loops() {
    let dir = tmp("hostile-loops");
    let tree = dir.join("tree");
    std::fs::create_dir_all(&tree).unwrap();
    let ran = ran_study(&tree, "ran");
    std::os::unix::fs::symlink(&tree, tree.join("self")).unwrap();
    std::os::unix::fs::symlink("..", ran.join("parent")).unwrap();
    std::os::unix::fs::symlink(&ran, tree.join("again")).unwrap();
    for cmd in ["report", "plot"] {
        let o = run_guarded(&[cmd, s(&tree)], Duration::from_secs(120))
            .unwrap_or_else(|| panic!("{cmd}: still walking after 120 s (a link loop)"));
        let out = String::from_utf8_lossy(&o.stdout);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{cmd}: {out}\n{err}");
        if cmd == "report" {
            // The one study's page, once (not again through `again`, `self` or `parent`).
            assert_eq!(out.matches("report.html").count(), 1, "{cmd}: {out}");
        }
        assert!(!err.contains("panicked"), "{cmd}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

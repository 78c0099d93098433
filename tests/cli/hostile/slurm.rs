//! Class 8: `contrib/slurm/submit.sh` checks every task's run with the binary
//! (`study --dry-run`) before it creates or submits anything: a broken study, or a shard folder
//! that holds another study, is refused (exit 2) with `sbatch` never called.

use super::*;

/// A fake `sbatch` in `dir/bin` that logs its calls to `dir/sbatch.log` and prints a job id.
fn fake_sbatch(dir: &Path) -> PathBuf {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let log = dir.join("sbatch.log");
    let script = format!("#!/bin/sh\necho \"$@\" >> '{}'\necho 42\n", log.display());
    let p = write(&bin, "sbatch", &script);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    bin
}

fn submit(dir: &Path, study: &Path, n: &str, out: &Path) -> Output {
    let path = format!(
        "{}:{}",
        fake_sbatch(dir).display(),
        std::env::var("PATH").unwrap_or_default()
    );
    std::process::Command::new("bash")
        .args(["contrib/slurm/submit.sh", s(study), n, s(out)])
        .env("PATH", path)
        .env("REHABTUNE", env!("CARGO_BIN_EXE_rehabtune"))
        .output()
        .expect("bash runs")
}

#[test]
#[cfg(unix)]
fn submit_checks_the_study_before_anything_is_queued() {
    let dir = tmp("hostile-slurm");
    let broken = write(
        &dir,
        "broken.toml",
        &synthetic(XY, "[solver]\nname = \"grid\"\n").replace("upper = 1.0", "upper = -1.0"),
    );
    let out = dir.join("out");
    let o = submit(&dir, &broken, "3", &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("broken.toml") && err.contains("nothing submitted"),
        "{err}"
    );
    assert!(!dir.join("sbatch.log").exists(), "sbatch was called: {err}");
    assert!(!out.exists(), "OUT was created");
    // A shard folder holding another study's log: refused too.
    let good = small_study(&dir);
    let other = ran_study(&dir, "other");
    let shard = out.join("shard-2-of-2");
    std::fs::create_dir_all(&out).unwrap();
    let text = std::fs::read_to_string(other.join("evaluations.jsonl"))
        .unwrap()
        .replace("seed = 11", "seed = 12");
    std::fs::create_dir_all(&shard).unwrap();
    std::fs::write(shard.join("evaluations.jsonl"), text).unwrap();
    let o = submit(&dir, &good, "2", &out);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!dir.join("sbatch.log").exists());
    assert!(!out.join("slurm").exists());
    // More shards than the sampling plan has points (2 x 2 = 4): refused, nothing queued.
    let out5 = dir.join("out5");
    let o = submit(&dir, &good, "5", &out5);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--shard 1/5") && err.contains("1..=4") && err.contains("nothing submitted"),
        "{err}"
    );
    assert!(!dir.join("sbatch.log").exists());
    assert!(!out5.exists(), "OUT was created");
    // A valid study is submitted: the array and the merge.
    std::fs::remove_dir_all(&out).unwrap();
    let o = submit(&dir, &good, "2", &out);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let calls = std::fs::read_to_string(dir.join("sbatch.log")).unwrap();
    assert_eq!(calls.lines().count(), 2, "{calls}");
    let _ = std::fs::remove_dir_all(&dir);
}

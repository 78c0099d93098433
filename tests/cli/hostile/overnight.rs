//! Overnight use: off a terminal a study prints a plain progress line (done of planned, rate,
//! ETA, best so far) at most every `--progress-every` seconds and once at the end; `-q`
//! silences it. The memory preflight of the full system counts threads × lanes runs. The
//! committed golden pages name the paths a user types.

use super::*;

fn progress_lines(stderr: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(stderr)
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .map(String::from)
        .collect()
}

#[test]
fn a_study_off_a_terminal_prints_progress_lines() {
    let dir = tmp("hostile-progress");
    let study = write(
        &dir,
        "s.toml",
        &synthetic(XY, "[solver]\nname = \"grid\"\n"),
    );
    let run = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec![
            "study",
            s(&study),
            "--out",
            s(&out),
            "--no-plots",
            "--no-sensitivity",
        ];
        args.extend(extra);
        expect(&args, 0, &[])
    };
    let every = progress_lines(&run("every", &["--progress-every", "0"]).stderr);
    assert!(every.len() >= 2, "{every:?}");
    let last = every.last().unwrap();
    assert!(
        last.starts_with("progress: 100/100 evaluations, "),
        "{last}"
    );
    assert!(last.contains("/s, done, best "), "{last}");
    assert!(
        every[0].contains("/100 evaluations") && every[0].contains("ETA"),
        "{every:?}"
    );
    // The default interval (60 s) on a study of a fraction of a second: the closing line only.
    let default = progress_lines(&run("default", &[]).stderr);
    assert_eq!(default.len(), 1, "{default:?}");
    let quiet = run("quiet", &["--progress-every", "0", "-q"]);
    assert!(progress_lines(&quiet.stderr).is_empty());
    expect(
        &[
            "study",
            s(&study),
            "--out",
            s(&dir.join("bad")),
            "--progress-every=-1",
        ],
        2,
        &["--progress-every -1", "allowed"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bytes the machine can give, as the binary reads them (`MemAvailable`).
fn available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

#[test]
fn the_full_systems_memory_check_counts_threads_times_lanes() {
    let Some(avail) = available() else {
        eprintln!("skipped: no /proc/meminfo on this platform");
        return;
    };
    let dir = tmp("hostile-memory");
    // One run records a fifth of the limit (half the available memory): 16 at once do not fit.
    let rows = (avail / 2 / 5) / 128;
    let duration = (rows as f64 * 1e-3).round();
    let study = write(
        &dir,
        "full.toml",
        &format!(
            "system = \"full\"\npreset = 3\n[config.gait]\nduration = {duration}\n\
             [[parameter]]\nkey = \"gait.period.k_p\"\nlower = 1.0\nupper = 10.0\npoints = 2\n\
             [[objective]]\nname = \"r\"\n[[objective.term]]\nmetric = \"gait.rrmse_hip\"\n\
             reduce = \"last\"\n[solver]\nname = \"grid\"\n"
        ),
    );
    let out = dir.join("out");
    let base = ["study", s(&study), "--out", s(&out), "--dry-run"];
    let mut one = base.to_vec();
    one.extend(["--threads", "1", "--lanes", "1"]);
    expect(&one, 0, &[]);
    let mut many = base.to_vec();
    many.extend(["--threads", "4", "--lanes", "4"]);
    expect(
        &many,
        2,
        &["16 full-system runs at once", "--threads 4 x --lanes 4"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_golden_pages_name_the_paths_a_user_types() {
    for d in std::fs::read_dir("results/golden").unwrap().flatten() {
        let page = d.path().join("report.html");
        let Ok(text) = std::fs::read_to_string(&page) else {
            continue;
        };
        let name = d.file_name().to_string_lossy().to_string();
        assert!(
            !text.contains("/tmp/"),
            "{}: names a temporary folder",
            page.display()
        );
        assert!(
            text.contains(&format!("rehabtune check results/golden/{name}/best.toml")),
            "{}: not the folder a user types",
            page.display()
        );
        assert!(
            text.contains(&format!("<title>Study {name}")),
            "{}",
            page.display()
        );
    }
}

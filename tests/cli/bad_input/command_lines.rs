//! Command lines and damaged study folders: refused, or recovered, never a mess.

use super::*;

#[test]
fn command_lines() {
    let dir = tmp("bad-cli");
    let study = small_study(&dir).display().to_string();
    let file = write(&dir, "a-file", "x").display().to_string();
    let mut cases: Vec<(Case, Vec<String>, Option<PathBuf>)> = vec![
        (
            case("threads_0", "--threads 0", &["--threads 0", "[1, 256]"]),
            vec![s("--threads"), s("0")],
            Some(dir.join("threads_0")),
        ),
        (
            case(
                "threads_1e6",
                "--threads 1000000",
                &["--threads 1000000", "[1, 256]"],
            ),
            vec![s("--threads"), s("1000000")],
            Some(dir.join("threads_1e6")),
        ),
        (
            case("lanes_3", "--lanes 3", &["--lanes 3", "1, 2, 4 or 8"]),
            vec![s("--lanes"), s("3")],
            Some(dir.join("lanes_3")),
        ),
        (
            case("shard_0", "--shard 0/2", &["--shard 0/2"]),
            vec![s("--shard"), s("0/2")],
            Some(dir.join("shard_0")),
        ),
        (
            case("shard_3_of_2", "--shard 3/2", &["--shard 3/2"]),
            vec![s("--shard"), s("3/2")],
            Some(dir.join("shard_3_of_2")),
        ),
        (
            case("out_is_a_file", "--out FILE", &["a-file", "not a folder"]),
            vec![],
            None,
        ),
        (
            case("out_under_a_file", "--out FILE/x", &["a-file", "is a file"]),
            vec![],
            None,
        ),
        (
            case(
                "out_cannot_be_created",
                "--out /proc/…",
                &[
                    "--out /proc/rehabtune-bad-input/study",
                    "cannot create the folder",
                ],
            ),
            vec![],
            None,
        ),
    ];
    cases.extend([
        (
            case("polish_0", "--polish 0", &["--polish 0", "[3, 1000000]"]),
            vec![s("--polish"), s("0")],
            Some(dir.join("polish_0")),
        ),
        (
            case(
                "polish_with_shard",
                "--polish --shard 1/2",
                &["--polish with --shard"],
            ),
            vec![s("--polish"), s("20"), s("--shard"), s("1/2")],
            Some(dir.join("polish_with_shard")),
        ),
    ]);
    for (c, extra, out) in &cases {
        let target = match c.name {
            "out_is_a_file" => file.clone(),
            "out_under_a_file" => format!("{file}/x"),
            "out_cannot_be_created" => s("/proc/rehabtune-bad-input/study"),
            _ => out.as_ref().unwrap().display().to_string(),
        };
        let mut args = vec![s("study"), study.clone(), s("--out"), target, s("--quiet")];
        args.extend(extra.iter().cloned());
        expect(c, &args, out.as_deref());
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    let c = case("missing_study_file", "", &["/nonexistent/study.toml"]);
    expect(&c, &[s("study"), s("/nonexistent/study.toml")], None);
    let c = case("bench_lanes_16", "", &["--lanes 16", "1, 2, 4 or 8"]);
    expect(&c, &[s("bench"), s("bws"), s("--lanes"), s("16")], None);
    let c = case("bench_gait_lanes_3", "", &["--lanes 3", "1, 2, 4 or 8"]);
    expect(&c, &[s("bench"), s("gait"), s("--lanes"), s("3")], None);
    // The refused `--threads 0` left nothing: the corrected command runs.
    let out = dir.join("threads_0");
    run_expect(
        &[
            "study",
            &study,
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "--quiet",
            "--no-plots",
        ],
        0,
    );
    // Other commands refuse an --out that cannot be created before they run, and a plot of
    // what is not a folder.
    let c = case(
        "simulate_out_cannot_be_created",
        "",
        &[
            "--out /proc/rehabtune-bad-input/run",
            "cannot create the folder",
        ],
    );
    expect(
        &c,
        &[
            s("simulate"),
            s("bws"),
            s("--scenario"),
            s("step"),
            s("--out"),
            s("/proc/rehabtune-bad-input/run"),
        ],
        None,
    );
    let c = case("plot_not_a_folder", "", &["a-file", "not a folder"]);
    expect(&c, &[s("plot"), file.clone()], None);
    // Other commands refuse an --out under a file too.
    let c = case("simulate_out_file", "", &["a-file", "is a file"]);
    expect(
        &c,
        &[
            s("simulate"),
            s("gait"),
            s("--condition"),
            s("1"),
            s("--out"),
            format!("{file}/run"),
        ],
        None,
    );
}

#[test]
fn damaged_study_folders() {
    let dir = tmp("bad-folders");
    let study = small_study(&dir).display().to_string();
    let ran = dir.join("ran");
    run_expect(
        &[
            "study",
            &study,
            "--out",
            ran.to_str().unwrap(),
            "--quiet",
            "--no-plots",
        ],
        0,
    );
    let log = std::fs::read_to_string(ran.join("evaluations.jsonl")).unwrap();
    // A folder holding `log` as its evaluation log.
    let folder = |name: &str, log: &str| {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("evaluations.jsonl"), log).unwrap();
        d
    };
    let garbage = folder("garbage", "garbage\n");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let mut lines: Vec<&str> = log.split_inclusive('\n').collect();
    lines.insert(2, "garbage\n");
    let corrupt = folder("corrupt", &lines.concat());
    // The log of another version of the study, ending in a torn line: refused untouched.
    let other_text = std::fs::read_to_string(&study)
        .unwrap()
        .replace("seed = 11", "seed = 12");
    let other_study = write(&dir, "other.toml", &other_text);
    let other = dir.join("other");
    run_expect(
        &[
            "study",
            other_study.to_str().unwrap(),
            "--out",
            other.to_str().unwrap(),
            "--quiet",
            "--no-plots",
        ],
        0,
    );
    let torn = format!(
        "{}{{\"id\":9,\"par",
        std::fs::read_to_string(other.join("evaluations.jsonl")).unwrap()
    );
    let other = folder("other", &torn);
    let resume = || vec![s("--resume")];
    let cases: Vec<(Case, &PathBuf, Vec<String>)> = vec![
        (
            case("resume_without_log", "", &["--resume", "evaluations.jsonl"]),
            &empty,
            resume(),
        ),
        (
            case("resume_garbage_log", "", &["--resume", "not a study log"]),
            &garbage,
            resume(),
        ),
        (
            case(
                "resume_corrupt_record",
                "",
                &["corrupt/evaluations.jsonl:3: corrupt record"],
            ),
            &corrupt,
            resume(),
        ),
        (
            case(
                "resume_another_version",
                "",
                &[
                    "different version of the study file",
                    "refusing to mix them",
                ],
            ),
            &other,
            resume(),
        ),
        (
            case(
                "resume_as_a_shard",
                "",
                &["is the log of the unsharded study, not of shard 1/2"],
            ),
            &ran,
            vec![s("--resume"), s("--shard"), s("1/2")],
        ),
        (
            case("run_twice", "", &["a study already ran here"]),
            &ran,
            vec![],
        ),
    ];
    // Every file of a folder, with its contents.
    let contents = |d: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| (p.clone(), std::fs::read(&p).unwrap_or_default()))
            .collect();
        v.sort();
        v
    };
    for (c, folder, extra) in &cases {
        let before = contents(folder);
        let mut args = vec![
            s("study"),
            study.clone(),
            s("--out"),
            folder.display().to_string(),
            s("--quiet"),
        ];
        args.extend(extra.iter().cloned());
        expect(c, &args, None);
        assert!(contents(folder) == before, "{}: the folder changed", c.name);
    }
    // A log edited behind the study's back (a record at a point the study does not ask for) is
    // bad input, for a sampling study and for Nelder–Mead, whose initial simplex argmin
    // evaluates with `unwrap` (this panicked).
    let nm = write(
        &dir,
        "nm.toml",
        &synthetic(
            XY,
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 10\n",
        ),
    );
    for (name, file) in [("edited_grid", PathBuf::from(&study)), ("edited_nm", nm)] {
        let out = dir.join(name);
        let args = |resume: bool| {
            let mut v = vec![
                s("study"),
                file.display().to_string(),
                s("--out"),
                out.display().to_string(),
                s("--quiet"),
                s("--no-plots"),
                s("--no-sensitivity"),
            ];
            if resume {
                v.push(s("--resume"));
            }
            v
        };
        let a: Vec<String> = args(false);
        run_expect(&a.iter().map(String::as_str).collect::<Vec<_>>(), 0);
        let log_path = out.join("evaluations.jsonl");
        let log = std::fs::read_to_string(&log_path).unwrap();
        let mut lines: Vec<String> = log.lines().map(String::from).collect();
        let mut r: serde_json::Value = serde_json::from_str(&lines[2]).unwrap();
        r["params"][0] = serde_json::json!(0.123);
        lines[2] = r.to_string();
        std::fs::write(&log_path, lines.join("\n") + "\n").unwrap();
        let c = case(
            name,
            "",
            &["--resume", "the log belongs to another study or version"],
        );
        expect(&c, &args(true), None);
    }
    // A merge whose --out cannot be created is refused before it writes.
    let c = case(
        "merge_out_cannot_be_created",
        "",
        &[
            "--out /proc/rehabtune-bad-input/merged",
            "cannot create the folder",
        ],
    );
    let args = [
        s("merge"),
        ran.display().to_string(),
        s("--out"),
        s("/proc/rehabtune-bad-input/merged"),
        s("--no-plots"),
    ];
    expect(&c, &args, None);
}

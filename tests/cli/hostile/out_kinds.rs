//! Class 3: no command writes into a folder that holds another kind of result: `study` (with or
//! without `--polish`) into a run or race folder, `race` into a study folder, `simulate` into a
//! study folder, `merge --out` inside one of its inputs. Each is refused (exit 2) naming the
//! folder and what it holds, and leaves it as it was; each command still continues its own kind.

use super::*;

#[test]
fn an_out_of_another_kind_is_refused_untouched() {
    let dir = tmp("hostile-out-kinds");
    let study = small_study(&dir);
    let finished = ran_study(&dir, "finished");
    // A `simulate` run folder (what `simulate` leaves: metrics.json and its tables).
    let run = dir.join("run");
    std::fs::create_dir_all(&run).unwrap();
    write(&run, "metrics.json", "{\"status\": \"ok\"}\n");
    write(&run, "timeseries.parquet", "not read");
    // A race folder.
    let race = dir.join("race");
    std::fs::create_dir_all(race.join("random/seed-1")).unwrap();
    write(&race, "race.json", "{}\n");
    let unknown = dir.join("unknown");
    std::fs::create_dir_all(&unknown).unwrap();
    write(&unknown, "notes.txt", "mine");
    let st = s(&study);
    let race_args = |out: &str| {
        vec![
            "race",
            st,
            "--solvers",
            "random",
            "--budget",
            "4",
            "--seeds",
            "1",
            "--out",
            out,
            "-q",
            "--no-plots",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    let cases: Vec<(Vec<String>, &Path, &[&str])> = vec![
        (
            ["study", st, "--out", s(&run), "-q"]
                .map(String::from)
                .to_vec(),
            &run,
            &[
                "--out",
                "simulation run folder",
                "metrics.json",
                "not a study folder",
            ],
        ),
        (
            ["study", st, "--out", s(&run), "--polish", "-q"]
                .map(String::from)
                .to_vec(),
            &run,
            &["simulation run folder"],
        ),
        (
            ["study", st, "--out", s(&race), "-q"]
                .map(String::from)
                .to_vec(),
            &race,
            &["a race folder"],
        ),
        (
            ["study", st, "--out", s(&unknown), "-q"]
                .map(String::from)
                .to_vec(),
            &unknown,
            &["other files", "notes.txt"],
        ),
        (
            race_args(s(&finished)),
            &finished,
            &["a study folder", "not a race folder"],
        ),
        (
            [
                "simulate",
                "gait",
                "--condition",
                "1",
                "--out",
                s(&finished),
            ]
            .map(String::from)
            .to_vec(),
            &finished,
            &["a study folder", "not a simulation run folder"],
        ),
        (
            ["simulate", "bws", "--scenario", "step", "--out", s(&race)]
                .map(String::from)
                .to_vec(),
            &race,
            &["a race folder"],
        ),
    ];
    for (args, folder, fragments) in &cases {
        let before = snapshot(folder);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        expect(&args, 2, fragments);
        assert_eq!(
            snapshot(folder),
            before,
            "{args:?} changed {}",
            folder.display()
        );
    }
    // Merge: an --out inside an input (or the input itself) is refused.
    let inside = finished.join("merged");
    expect(
        &["merge", s(&finished), "--out", s(&inside)],
        2,
        &["inside the input folder"],
    );
    assert!(!inside.exists());
    // Each command continues its own kind: a study resumes its folder.
    expect(
        &[
            "study",
            st,
            "--out",
            s(&finished),
            "--resume",
            "-q",
            "--no-plots",
        ],
        0,
        &[],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

//! Shards: three shards of a sampling study, merged, equal the unsharded study.

use crate::tune_common;

use tune_common::*;

#[test]
fn three_shards_merged_equal_the_unsharded_study() {
    let dir = tmp("shards");
    for (name, tail) in [
        ("grid", "[solver]\nname = \"grid\"\nbatch = 10\n"),
        ("random", "[solver]\nname = \"random\"\nsamples = 101\n"),
    ] {
        // Two objectives, so that the Pareto front is compared too.
        let text = format!(
            "{}\n[[objective]]\nname = \"g\"\n[[objective.term]]\nmetric = \"err\"\nreduce = \"last\"\n[[objective.term]]\nmetric = \"q_final\"\n",
            synthetic(&format!("{XY}{N}"), tail)
        );
        let file = write(&dir, &format!("{name}.toml"), &text);
        let f = file.to_str().unwrap();
        let whole = dir.join(format!("{name}-whole"));
        run_expect(&["study", f, "--out", whole.to_str().unwrap()], 0);
        let mut shards = Vec::new();
        for k in 1..=3 {
            let o = dir.join(format!("{name}-shard{k}"));
            run_expect(
                &[
                    "study",
                    f,
                    "--out",
                    o.to_str().unwrap(),
                    "--shard",
                    &format!("{k}/3"),
                    "--threads",
                    "1",
                ],
                0,
            );
            shards.push(o.to_str().unwrap().to_string());
        }
        let merged = dir.join(format!("{name}-merged"));
        let mut args = vec!["merge"];
        args.extend(shards.iter().map(String::as_str));
        args.extend(["--out", merged.to_str().unwrap()]);
        run_expect(&args, 0);
        for t in ["evaluations.parquet", "pareto.parquet"] {
            let a = parquet_no_wall(&whole.join(t));
            let b = parquet_no_wall(&merged.join(t));
            assert!(a.height() > 0, "{name} {t}");
            assert_frames_equal(&a, &b);
        }
        assert_eq!(
            std::fs::read(whole.join("best.toml")).unwrap(),
            std::fs::read(merged.join("best.toml")).unwrap()
        );
        // The merge analyses the merged best's sensitivity as the unsharded study does.
        assert_frames_equal(
            &parquet(&whole.join("sensitivity.parquet")),
            &parquet(&merged.join("sensitivity.parquet")),
        );
        // The merged folder has the whole study's log (no shard), so it merges again to the
        // same tables.
        let log = std::fs::read_to_string(merged.join("evaluations.jsonl")).unwrap();
        let whole_log = std::fs::read_to_string(whole.join("evaluations.jsonl")).unwrap();
        assert_eq!(log.lines().count(), whole_log.lines().count(), "{name}");
        assert!(
            log.lines().next().unwrap().contains("\"shard\":null"),
            "{name}"
        );
        let again = dir.join(format!("{name}-merged-again"));
        run_expect(
            &[
                "merge",
                merged.to_str().unwrap(),
                "--out",
                again.to_str().unwrap(),
            ],
            0,
        );
        assert_frames_equal(
            &parquet_no_wall(&merged.join("evaluations.parquet")),
            &parquet_no_wall(&again.join("evaluations.parquet")),
        );
        // Each shard holds about a third.
        let n = parquet(&whole.join("evaluations.parquet")).height();
        let s1 = parquet(&std::path::Path::new(&shards[0]).join("evaluations.parquet")).height();
        assert_eq!(s1, n.div_ceil(3));
    }
}

#[test]
fn shards_need_a_valid_slice() {
    let dir = tmp("shards-bad");
    let o = dir.join("o");
    let g = write(
        &dir,
        "g.toml",
        &synthetic(XY, "[solver]\nname = \"grid\"\n"),
    );
    for bad in ["0/3", "4/3", "x"] {
        run_expect(
            &[
                "study",
                g.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
                "--shard",
                bad,
            ],
            2,
        );
    }
}

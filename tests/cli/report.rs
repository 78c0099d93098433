//! The HTML report (`report.html`): written by `study`, `merge` and `report DIR`; one table row
//! per evaluation; hostile study text shown as text, never markup; no external URL; the
//! `reproduce` page with every claim and figure. (The pages in a real browser: `.ci/browser.sh`.)

use crate::tune_common;

use std::path::Path;

use tune_common::*;

/// The embedded JSON of element `id`.
fn embedded(html: &str, id: &str) -> serde_json::Value {
    let open = format!("<script type=\"application/json\" id=\"{id}\">");
    let a = html
        .find(&open)
        .unwrap_or_else(|| panic!("no {id} element"))
        + open.len();
    let b = a + html[a..].find("</script>").unwrap();
    serde_json::from_str(&html[a..b]).unwrap()
}

/// Every `src`/`href` attribute value of a page.
fn links(html: &str) -> Vec<String> {
    let mut out = Vec::new();
    for attr in ["src=", "href="] {
        for (i, _) in html.match_indices(attr) {
            // An attribute's value is quoted; escaped text (`src=&quot;…`) is not one.
            let rest = &html[i + attr.len()..];
            let Some(rest) = rest.strip_prefix(['"', '\'']) else {
                continue;
            };
            let v: String = rest
                .chars()
                .take_while(|c| !matches!(c, '"' | '\'' | ' ' | '>'))
                .collect();
            out.push(v);
        }
    }
    out
}

fn assert_self_contained(html: &str) {
    for l in links(html) {
        assert!(l.starts_with('#'), "link or source outside the page: {l}");
    }
    assert!(!html.contains("<link"), "no external style sheet");
    assert!(!html.contains("@import"), "no imported style sheet");
    // Every script element the page opens is one it closes: no text closed one early.
    assert_eq!(
        html.matches("<script").count(),
        html.matches("</script>").count()
    );
}

const HOSTILE: &str =
    "# </script><script>alert(1)</script> <img src=\"https://example.com/x.png\">\n\
    description = \"</script><b>bold?</b> & <a href='http://example.com'>x</a>\"\n";

#[test]
fn study_page_holds_every_evaluation_and_escapes_the_study_text() {
    let dir = tmp("report-study");
    let text = synthetic(XY, "[solver]\nname = \"grid\"\n").replacen(
        "seed = 11\n",
        &format!("seed = 11\n{HOSTILE}"),
        1,
    );
    let file = write(&dir, "hostile.toml", &text);
    let out = dir.join("out");
    let o = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        0,
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("report.html"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_self_contained(&html);
    assert!(!html.contains("<b>bold?</b>") && !html.contains("<a href='http"));
    assert!(html.contains("&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;"));
    let data = embedded(&html, "evals-data");
    let rows = data["rows"].as_array().unwrap();
    assert_eq!(
        rows.len(),
        100,
        "one row per evaluation of the 10 x 10 grid"
    );
    let cols: Vec<&str> = data["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(cols[0], "id");
    for c in ["gait.waveform.gains.hip.k_s", "f", "status", "message"] {
        assert!(cols.contains(&c), "column {c} in {cols:?}");
    }
    let ids: Vec<u64> = rows.iter().map(|r| r[0].as_u64().unwrap()).collect();
    assert_eq!(ids, (0..100).collect::<Vec<_>>());
    // The best of the table is the summary's, and the answer names it with its commands.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(data["best"], summary["best"]["id"]);
    let f = cols.iter().position(|c| *c == "f").unwrap();
    let min = rows
        .iter()
        .map(|r| r[f].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(min, summary["best"]["objectives"]["f"].as_f64().unwrap());
    assert!(html.contains(&format!("rehabtune check {}/best.toml", out.display())));
    assert!(html.contains("--resume"));
    // What ran: recorded threads and wall time; the figures inline with captions and alt text.
    assert!(summary["run"]["threads"].as_u64().unwrap() >= 1);
    assert!(html.contains("evaluations per second"));
    assert!(html.contains("<svg") && html.contains("role=\"img\" aria-label="));
    assert_eq!(
        html.matches("<figure>").count(),
        html.matches("<figcaption>").count()
    );
    assert!(
        html.contains("Sensitivity of the best point")
            && html.contains("table class=\"sensitivity\"")
    );
}

#[test]
fn merge_and_report_write_pages_and_bad_folders_are_refused() {
    let dir = tmp("report-merge");
    let file = write(
        &dir,
        "grid.toml",
        &synthetic(XY, "[solver]\nname = \"grid\"\n"),
    );
    let mut shards = Vec::new();
    for k in 1..=2 {
        let o = dir.join(format!("shard{k}"));
        run_expect(
            &[
                "study",
                file.to_str().unwrap(),
                "--out",
                o.to_str().unwrap(),
                "--shard",
                &format!("{k}/2"),
            ],
            0,
        );
        let html = std::fs::read_to_string(o.join("report.html")).unwrap();
        assert!(
            html.contains(&format!("--shard {k}/2")),
            "the resume command of shard {k}"
        );
        shards.push(o.to_str().unwrap().to_string());
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(String::as_str));
    args.extend(["--out", merged.to_str().unwrap()]);
    run_expect(&args, 0);
    let html = std::fs::read_to_string(merged.join("report.html")).unwrap();
    assert_eq!(
        embedded(&html, "evals-data")["rows"]
            .as_array()
            .unwrap()
            .len(),
        100
    );
    // `report DIR` on the tree: a page per study folder, rewritten in place.
    std::fs::remove_file(merged.join("report.html")).unwrap();
    let o = run_expect(&["report", dir.to_str().unwrap()], 0);
    assert_eq!(
        String::from_utf8_lossy(&o.stdout)
            .matches("report.html")
            .count(),
        3
    );
    assert!(merged.join("report.html").is_file());
    let o = run_expect(&["report", dir.join("missing").to_str().unwrap()], 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing"));
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    run_expect(&["report", empty.to_str().unwrap()], 1);
}

#[test]
fn the_committed_reproduce_page_has_every_claim_and_figure() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/paper");
    let html = std::fs::read_to_string(root.join("report.html")).unwrap();
    assert_self_contained(&html);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("summary.json")).unwrap()).unwrap();
    for c in summary["claims"].as_array().unwrap() {
        assert!(html.contains(&format!("<b>{}</b>", c["id"].as_str().unwrap())));
    }
    let svgs = walk_svgs(&root);
    assert!(svgs > 30);
    assert_eq!(
        html.matches("<figure>").count(),
        svgs,
        "every figure inline"
    );
    assert_eq!(html.matches("<figcaption>").count(), svgs);
    let times = embedded(&html, "run-times");
    assert_eq!(
        times["experiments"].as_array().unwrap().len(),
        summary["experiments"].as_array().unwrap().len()
    );
}

fn walk_svgs(dir: &Path) -> usize {
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            n += walk_svgs(&p);
        } else if p.extension().is_some_and(|x| x == "svg") {
            n += 1;
        }
    }
    n
}

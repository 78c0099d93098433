//! Class 9: a plan is bounded before it costs: a chain of more than 100 `[[phase]]` tables is
//! refused (exit 2) naming the limit, before any is read; 100 are accepted.

use super::*;

fn chain(n: usize) -> String {
    synthetic(XY, &"[[phase]]\nname = \"random\"\nsamples = 1\n".repeat(n))
}

#[test]
fn a_chain_has_at_most_100_phases() {
    let dir = tmp("hostile-phases");
    for n in [101, 10_000] {
        let f = write(&dir, &format!("p{n}.toml"), &chain(n));
        let out = dir.join(format!("out{n}"));
        expect(
            &["study", s(&f), "--out", s(&out), "-q"],
            2,
            &[&format!("{n} [[phase]] tables"), "at most 100 phases"],
        );
        assert!(!out.exists());
    }
    let f = write(&dir, "p100.toml", &chain(100));
    let out = dir.join("out100");
    let o = expect(&["study", s(&f), "--out", s(&out), "--dry-run"], 0, &[]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("100 evaluations planned"));
    assert!(!out.exists(), "a dry run creates nothing");
    let _ = std::fs::remove_dir_all(&dir);
}

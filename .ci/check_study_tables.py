"""Open a study's Parquet tables with pyarrow and check their columns and row counts.

Usage: python3 .ci/check_study_tables.py OUT_DIR ROWS PARAM... -- OBJECTIVE...
A real client of the tables rehabtune writes (evaluations.parquet, pareto.parquet,
sensitivity.parquet).
"""
import json
import sys

import pyarrow.parquet as pq


def main(argv):
    out, rows = argv[1], int(argv[2])
    rest = argv[3:]
    sep = rest.index("--")
    params, objectives = rest[:sep], rest[sep + 1:]
    t = pq.read_table(f"{out}/evaluations.parquet")
    cols = t.column_names
    required = ["id", *params, *objectives, "status", "message", "wall_time"]
    missing = [c for c in required if c not in cols]
    assert not missing, f"evaluations.parquet lacks {missing}; has {cols}"
    assert t.num_rows == rows, f"evaluations.parquet has {t.num_rows} rows, expected {rows}"
    ids = t.column("id").to_pylist()
    assert ids == sorted(ids) and len(set(ids)) == len(ids), "ids not sorted and unique"
    assert str(t.schema.field("wall_time").type) == "double"
    statuses = set(t.column("status").to_pylist())
    assert statuses <= {"ok", "infeasible", "diverged", "failed", "capped"}, statuses
    summary = json.load(open(f"{out}/summary.json"))
    assert summary["evaluations"] == rows, summary["evaluations"]
    if "capped" in statuses:
        # A capped row records its lower bound, where it stopped and the full run's length.
        for c in ["cap_bound", "cap_stopped_at", "cap_full_time", "cap_share"]:
            assert c in cols, f"capped rows but no {c}; has {cols}"
        status = t.column("status").to_pylist()
        bound = t.column("cap_bound").to_pylist()
        share = t.column("cap_share").to_pylist()
        for s, b, f in zip(status, bound, share):
            if s == "capped":
                assert b is not None and f is not None and 0.0 <= f <= 1.0, (b, f)
        n = status.count("capped")
        assert summary["capping"]["capped"] == n, (summary["capping"], n)
        assert summary["capping"]["simulated_s_saved"] > 0, summary["capping"]
    if len(objectives) == 2:
        p = pq.read_table(f"{out}/pareto.parquet")
        assert 1 <= p.num_rows <= rows, p.num_rows
        assert all(c in p.column_names for c in objectives)
    sens = f"{out}/sensitivity.parquet"
    try:
        st = pq.read_table(sens)
    except FileNotFoundError:
        st = None
    if st is not None:
        # the best point, ±δ for each parameter, and the Monte-Carlo cloud (32 points)
        assert st.num_rows == 1 + 2 * len(params) + 32, st.num_rows
        need = ["kind", "parameter", "offset", *params, *objectives, "status"]
        assert all(c in st.column_names for c in need), st.column_names
        print(f"{sens}: {st.num_rows} rows: ok")
    shown = cols if len(cols) <= 12 else cols[:6] + ["…"] + cols[-4:]
    print(f"{out}: {t.num_rows} rows, {len(cols)} columns {shown}: ok")


if __name__ == "__main__":
    main(sys.argv)

#!/usr/bin/env bash
# CI: the shipped Slurm recipe (contrib/slurm/) on a real single-node Slurm cluster.
#
# Installs Debian's slurmctld, slurmd, slurm-client and munge, writes a one-node slurm.conf
# (this machine, CPUs = nproc, proctrack/linuxproc, task/none, munge auth, every state and log
# file under a temporary folder), starts munged, slurmctld and slurmd as root and submits
# contrib/slurm/submit.sh for (a) a grid study of the real gait model in 3 shards and (b) a
# CMA-ES study in 3 restarts, and (c) cancels a shard mid-run with scancel and resubmits it.
# Asserts (a) the merged grid equals the unsharded run, (b) the merged restarts' best is the best
# of the same restarts run locally one by one, (c) the cancelled-and-resumed shard merges to the
# same result as (a). The node and the controller are addressed as 127.0.0.1 (the machine's
# hostname, its only node), so no Slurm traffic leaves the machine. Every daemon started here is
# stopped by its pid on exit, failure included.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

if [ "${1:-}" != "--cluster" ]; then
  echo "== Slurm: install (Debian packages)"
  export DEBIAN_FRONTEND=noninteractive
  apt-get -o DPkg::Lock::Timeout=600 update -qq
  apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends \
    slurmctld slurmd slurm-client munge >/dev/null
  python3 -c 'import pyarrow' 2>/dev/null || python3 -m pip install --quiet pyarrow
fi

t_start=$(date +%s)
bin="$repo/target/release/rehabtune"
export REHABTUNE="$bin"
tmp=$(mktemp -d /tmp/rehabtune-slurm.XXXXXX)
pids=()
cleanup() {
  local rc=$?
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    kill "${pids[i]}" 2>/dev/null || true
  done
  for p in "${pids[@]}"; do
    wait "$p" 2>/dev/null || true
  done
  if [ "$rc" -ne 0 ]; then
    echo "== Slurm step failed (exit $rc); daemon logs:" >&2
    tail -n 30 "$tmp"/*.log "$tmp"/munge/*.log "$tmp"/*/slurm/*.out 2>/dev/null >&2 || true
  fi
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT

echo "== Slurm: start a one-node cluster"
host=$(hostname -s)
mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool"
chmod 700 "$tmp/munge"
head -c 1024 /dev/urandom >"$tmp/munge/munge.key"
chmod 400 "$tmp/munge/munge.key"
socket="$tmp/munge/munge.socket"
munged --foreground --force --key-file="$tmp/munge/munge.key" --socket="$socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
  --seed-file="$tmp/munge/munged.seed" >>"$tmp/munge/munged.log" 2>&1 &
pids+=($!)
export SLURM_CONF="$tmp/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=rehabtune-ci
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=6817
SlurmdPort=6818
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=ci Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
for _ in $(seq 50); do [ -S "$socket" ] && break; sleep 0.1; done
slurmctld -D -i -f "$SLURM_CONF" >>"$tmp/slurmctld.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >>"$tmp/slurmd.log" 2>&1 &
pids+=($!)
for i in $(seq 120); do
  for p in "${pids[@]}"; do
    kill -0 "$p" 2>/dev/null || { echo "a Slurm daemon (pid $p) exited" >&2; exit 1; }
  done
  state=$(timeout 10 sinfo -h -N -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  [ "$i" -eq 120 ] && { echo "the node is not idle after 120 s: '$state'" >&2; exit 1; }
  sleep 1
done
echo "node $host idle after $(($(date +%s) - t_start)) s"

# Wait until job $1 has left the queue; fail unless it COMPLETED.
wait_job() {
  while [ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; do sleep 0.5; done
  local st
  st=$(scontrol show job "$1" | grep -o 'JobState=[A-Z_]*' | sort -u | tr '\n' ' ')
  case "$st" in
    "JobState=COMPLETED ") ;;
    *) echo "job $1 ended $st" >&2; exit 1 ;;
  esac
}
# The job ids submit.sh printed.
job_ids() { grep -o 'job [0-9]*' | awk '{print $2}' | tr '\n' ' '; }

gait_head='system = "gait"
preset = 2
seed = 2
penalty = 100.0
[[parameter]]
key = "gait.period.k_p"
lower = 0.25
upper = 10.0
scale = "log"
points = 10
start = 2.5
[[parameter]]
key = "gait.period.k_i"
lower = 0.1
upper = 5.0
scale = "log"
points = 10
start = 1.1
[[objective]]
name = "period_settling"
[[objective.term]]
metric = "period"
reduce = "settle_time"
target = 2.0
tolerance = 0.02
times = "ref_cycle_start"
[[objective.term]]
metric = "period"
reduce = "overshoot"
target = 2.0
weight = 10.0'
cat >"$tmp/grid.toml" <<EOF
$gait_head
[[parameter]]
key = "gait.period.n_win"
kind = "integer"
lower = 1
upper = 8
values = [1, 2, 4, 8]
start = 2
[solver]
name = "grid"
batch = 2
EOF
cat >"$tmp/cmaes.toml" <<EOF
$gait_head
[solver]
name = "cmaes"
[budget]
max_evaluations = 40
EOF

echo "== Slurm: (a) grid study, 3 shards, and (b) CMA-ES study, 3 restarts"
export CPUS=1 TIME=00:10:00
# What submit.sh prints goes to this script's own stdout (`tee /dev/stderr` would reopen, and
# truncate, a log file that stderr is).
submitted=$(contrib/slurm/submit.sh "$tmp/grid.toml" 3 "$tmp/grid")
echo "$submitted"
grid_jobs=$(job_ids <<<"$submitted")
submitted=$(contrib/slurm/submit.sh "$tmp/cmaes.toml" 3 "$tmp/cmaes")
echo "$submitted"
cmaes_jobs=$(job_ids <<<"$submitted")
# Meanwhile, the references run here, outside Slurm.
"$bin" study "$tmp/grid.toml" --out "$tmp/grid-local" -q --no-plots --threads 1 >/dev/null
for k in 1 2 3; do
  "$bin" study "$tmp/cmaes.toml" --shard "$k/3" --out "$tmp/cmaes-local-$k" -q --no-plots \
    --threads 1 >/dev/null
done
for j in $grid_jobs $cmaes_jobs; do wait_job "$j"; done

echo "== Slurm: (c) a shard cancelled mid-run, resubmitted with --resume"
mkdir -p "$tmp/cancel/slurm"
cp -r "$tmp/grid/shard-1-of-3" "$tmp/grid/shard-3-of-3" "$tmp/cancel/"
log="$tmp/cancel/shard-2-of-3/evaluations.jsonl"
job=$(sbatch --parsable --array=2 --cpus-per-task=1 --output="$tmp/cancel/slurm/shard-%a.out" \
  contrib/slurm/array.sh "$tmp/grid.toml" "$tmp/cancel" 3)
job=${job%%;*}
for _ in $(seq 600); do
  [ -f "$log" ] && [ "$(wc -l <"$log")" -gt 6 ] && break
  sleep 0.05
done
scancel "$job"
while [ -n "$(squeue -h -j "$job" -o %i 2>/dev/null)" ]; do sleep 0.2; done
before=$(($(wc -l <"$log") - 1))
echo "cancelled with $before of 133 evaluations logged"
[ "$before" -lt 133 ] || { echo "the shard finished before scancel" >&2; exit 1; }
# The merge names the unfinished shard and refuses.
if "$bin" merge "$tmp"/cancel/shard-* --out "$tmp/cancel/refused" 2>"$tmp/refused.err"; then
  echo "merge of a cancelled shard succeeded" >&2
  exit 1
fi
grep -q "shard 2/3: .* evaluations missing" "$tmp/refused.err"
job=$(sbatch --parsable --array=2 --cpus-per-task=1 --open-mode=append \
  --output="$tmp/cancel/slurm/shard-%a.out" contrib/slurm/array.sh "$tmp/grid.toml" "$tmp/cancel" 3)
job=${job%%;*}
wait_job "$job"
grep -q -- "--resume" "$tmp/cancel/slurm/shard-2.out"
job=$(sbatch --parsable --cpus-per-task=1 --output="$tmp/cancel/slurm/merge.out" \
  contrib/slurm/merge.sh "$tmp/cancel" 3)
wait_job "${job%%;*}"

echo "== Slurm: compare"
python3 - "$tmp" <<'PY'
import sys, tomllib
import pyarrow.parquet as pq

tmp = sys.argv[1]

def rows(path):
    """The table less wall_time, every value as its exact repr (floats round-trip)."""
    t = pq.read_table(path)
    t = t.drop_columns(["wall_time"])
    return t.column_names, [repr(r) for r in t.to_pylist()]

def best(path):
    with open(path, "rb") as f:
        b = tomllib.load(f)
    return b["parameters"], b["objectives"]

def same_result(a, b, what):
    """The same points in the same order and the same best.toml; rows that ran to their end in
    both runs identical. Exact capping stops a run once its lower bound reaches the cap of the
    decision it feeds, and a shard's caps come from its own finished batches, so a row may be
    capped in one run and not in the other: its parameters are the same and its recorded bound
    is <= the value the other run computed."""
    params, objectives = best(f"{b}/best.toml")
    assert (params, objectives) == best(f"{a}/best.toml"), f"{what}: best.toml differs"
    ta, tb = (pq.read_table(f"{x}/evaluations.parquet").drop_columns(["wall_time"]).to_pylist()
              for x in (a, b))
    assert len(ta) == len(tb), f"{what}: {len(ta)} != {len(tb)} evaluations"
    capped = 0
    for ra, rb in zip(ta, tb):
        keys = ["id", *params]
        assert [ra[k] for k in keys] == [rb[k] for k in keys], f"{what}: points differ at {ra['id']}"
        if "capped" in (ra["status"], rb["status"]):
            capped += 1
            for r, o in ((ra, rb), (rb, ra)):
                if r["status"] == "capped" and o["status"] == "ok":
                    for k in objectives:
                        assert r[k] <= o[k], f"{what}: capped bound {r[k]} > {o[k]} at {r['id']}"
            continue
        ca = {k: v for k, v in ra.items() if not k.startswith("cap_")}
        cb = {k: v for k, v in rb.items() if not k.startswith("cap_")}
        assert repr(ca) == repr(cb), f"{what}: evaluation {ra['id']} differs"
    print(f"{what}: {len(ta)} evaluations ({capped} capped in one run or both) and best.toml equal")

# (a) Three Slurm shards merged == the unsharded run.
same_result(f"{tmp}/grid-local", f"{tmp}/grid/merged", "(a) grid, merged vs unsharded")
assert len(rows(f"{tmp}/grid/merged/evaluations.parquet")[1]) == 400

# (b) The merged restarts' best == the best of the restarts run locally one by one.
cands = []
for k in (1, 2, 3):
    d = f"{tmp}/cmaes-local-{k}"
    t = pq.read_table(f"{d}/evaluations.parquet").to_pylist()
    for r in t:
        if r["status"] == "ok":
            cands.append((r["period_settling"], k, r["id"], r))
    # Each restart's evaluations as Slurm ran them.
    m = pq.read_table(f"{tmp}/cmaes/merged/evaluations.parquet").to_pylist()
    # (The merged table has the union of the restarts' metric columns: per-cycle metrics that
    # another restart has more of are empty here.)
    cols = [c for c in pq.read_table(f"{d}/evaluations.parquet").column_names if c != "wall_time"]
    mine = [r for r in m if r["restart"] == k]
    extra = {c for r in mine for c, v in r.items() if c not in cols + ["restart", "wall_time"] and v is not None}
    assert not extra, f"(b) restart {k}: values in columns {extra} it does not have"
    mine = [{c: r[c] for c in cols} for r in mine]
    local = [{c: r[c] for c in cols} for r in t]
    assert repr(mine) == repr(local), f"(b) restart {k} differs from its local run"
f, k, i, r = min(cands, key=lambda c: (c[0], c[1], c[2]))
with open(f"{tmp}/cmaes/merged/best.toml", "rb") as fh:
    b = tomllib.load(fh)
assert (b["restart"], b["id"]) == (k, i), (b["restart"], b["id"], k, i)
assert b["objectives"]["period_settling"] == f
for key, v in b["parameters"].items():
    assert r[key] == v, (key, r[key], v)
print(f"(b) CMA-ES: merged best = restart {k} #{i}, {f}, as the local restarts")

# (c) Cancelled, resubmitted with --resume, merged == the unsharded run.
same_result(f"{tmp}/grid-local", f"{tmp}/cancel/merged", "(c) cancelled and resumed shard")
PY
"$bin" check "$tmp/grid/merged/best.toml" "$tmp/cmaes/merged/best.toml"
echo "Slurm step: $(($(date +%s) - t_start)) s"

#!/usr/bin/env bash
# CI: the report pages in a real browser (Debian's chromium, headless, from file://): no console
# error, no network request, one row per evaluation, sorting by the objective puts the best
# first (click, Enter, #sort=objective), the top of the page is not blank. Needs the release
# binary; root (apt-get) on Debian.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)

if ! command -v chromium >/dev/null; then
  apt-get update -qq -o DPkg::Lock::Timeout=600
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=600 chromium >/dev/null
fi
python3 -m pip install --quiet websockets pillow

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# A small grid study whose file holds hostile text (it must show as text, never run).
cat > "$tmp/hostile.toml" <<'TOML'
# </script><script>alert("comment")</script> <img src="https://example.com/x.png">
system = "synthetic"
description = "</script><script>alert(1)</script> & <b>not bold</b>"
seed = 3
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
points = 6
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
points = 5
[[objective]]
name = "f"
[[objective.term]]
metric = "f"
[solver]
name = "grid"
TOML
# 10 000 evaluations: the table must stay usable.
cat > "$tmp/large.toml" <<'TOML'
system = "synthetic"
seed = 4
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
[[objective]]
name = "f"
[[objective.term]]
metric = "f"
[solver]
name = "lhs"
samples = 10000
TOML
./target/release/rehabtune study "$tmp/hostile.toml" --out "$tmp/hostile" --quiet >/dev/null
./target/release/rehabtune study "$tmp/large.toml" --out "$tmp/large" --quiet --no-plots >/dev/null
python3 .ci/browser_check.py "$(command -v chromium)" "$tmp" \
  "$tmp/hostile/report.html" --study "$tmp/hostile/summary.json" \
  "$tmp/large/report.html" --study "$tmp/large/summary.json" \
  "$tmp/large/report.html" --study "$tmp/large/summary.json" --all-rows \
  results/paper/report.html
echo "browser checks in $(( $(date +%s) - start )) s"

#!/usr/bin/env bash
# Wall-clock timing of the sweeps of issue 6 (targets: default sweep ≤ 3 s, full report
# grid ≤ 60 s on the 2-core machine). Builds the release binary, then times each sweep
# RUNS times (default 5), identification included, and prints the medians.
# Usage: [RUNS=5] benches/sweep_timing.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release -q -p ridectl-cli
bin="$PWD/target/release/ridectl"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat > "$work/grid.toml" <<'TOML'
# The full report grid: 3 roads × 5 controllers × 80 speeds, 7-DOF modified HMMWV.
[sweep]
roads = ["sine", "perryman3", "curb"]
speeds_kmh = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45, 46, 47, 48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64, 65, 66, 67, 68, 69, 70, 71, 72, 73, 74, 75, 76, 77, 78, 79, 80]
controllers = ["passive", "gpc-implicit", "gpc-explicit", "gpc-preview", "gpc-constrained"]
log_speeds_kmh = [50]
TOML
# Median wall time of RUNS runs (default 5) of a command, identification included.
run() {
  local name="$1"; shift
  python3 - "$name" "${RUNS:-5}" "$@" <<'PY'
import statistics, subprocess, sys, time
name, runs, cmd = sys.argv[1], int(sys.argv[2]), sys.argv[3:] + ["-q"]
times = []
for _ in range(runs):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    times.append(time.perf_counter() - t0)
print(f"{name}: median {statistics.median(times):.3f} s (min {min(times):.3f}, max {max(times):.3f}, {runs} runs)")
PY
}
run "default sweep (Sine, 4 controllers, 16 speeds)" "$bin" sweep -o "$work/default"
RUNS="${GRID_RUNS:-3}" run "full report grid (3 roads x 5 controllers x 80 speeds)" "$bin" sweep -c "$work/grid.toml" -o "$work/grid"
wc -l < "$work/grid/summary.csv" | awk '{print "grid rows:", $1 - 1}'

#!/usr/bin/env bash
# Benchmarks against what users would otherwise use, measured side by side in one run (issue 7):
#
#   bash tests/bench/run.sh            full: 20 s closed loops, more repetitions (about 2 minutes)
#   bash tests/bench/run.sh --quick    quick: 2 s closed loops, few repetitions (what tests/run.sh runs)
#
# Builds the small release binary wagon_bench (physics crates only, no ROS), runs the in-process
# benchmarks and the Python baselines (SciPy, python-control, in the test venv), checks that every
# method agrees on the coach displacement, and prints one table of medians and ratios. The JSON of
# every part stays in target/bench/ (or $CARGO_TARGET_DIR/bench/). BENCHMARKS.md explains the table.
#
# Adding a part: write a JSON file of rows (format in tests/bench/table.py) into "$results" below;
# table.py prints it in its section ("dds", "recorder", ...).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"

quick=0
case "${1:-}" in
    --quick) quick=1 ;;
    "") ;;
    *) echo "usage: bash tests/bench/run.sh [--quick]" >&2; exit 2 ;;
esac
if [ "$quick" = 1 ]; then
    duration=2 rust_reps=5 py_reps=3 py_slow_reps=1 plant_steps=1000000 plant_reps=5 tune_reps=5
else
    duration=20 rust_reps=21 py_reps=5 py_slow_reps=5 plant_steps=2000000 plant_reps=21 tune_reps=21
fi

# The Python baselines run in the test venv (the one tests/run.sh makes), with its requirements.
venv="${WAGON_VENV:-$root/.venv}"
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import scipy, control' 2>/dev/null; then
    echo "== installing the Python baselines into $venv (requirements-test.txt)"
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --disable-pip-version-check -r requirements-test.txt
    cp requirements-test.txt "$venv/.installed-requirements"
fi
py="$venv/bin/python"

target="${CARGO_TARGET_DIR:-$root/target}"
results="$target/bench/$([ "$quick" = 1 ] && echo quick || echo full)"
rm -rf "$results"
mkdir -p "$results"

echo "== building wagon_bench (release)"
cargo build --release --locked -q -p wagon_bench
bench="$target/release/wagon_bench"

echo "== in process: the paper's PID closed loop, ${duration} s of sim time"
"$bench" model > "$results/model.json"
"$bench" closed-loop --duration "$duration" --reps "$rust_reps" --trace "$results/rust_trace.json" \
    > "$results/10-closed_loop.json"
# One thread on each side: OpenBLAS's default threads spin on the second core and make these
# small-matrix calls no faster (BENCHMARKS.md).
OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 "$py" tests/bench/closed_loop.py --model "$results/model.json" --rust-trace "$results/rust_trace.json" \
    --duration "$duration" --reps "$py_reps" --slow-reps "$py_slow_reps" --out "$results/11-closed_loop_python.json"

echo "== in process: plant stepping and the Ziegler-Nichols tuner"
"$bench" plant --steps "$plant_steps" --reps "$plant_reps" > "$results/20-plant.json"
"$bench" tune --reps "$tune_reps" > "$results/30-tune.json"

# DDS lockstep (three Rust nodes, rclpy controller, round trip): to be added here, inside a private
# network namespace as tests/bench/dds_lockstep.sh does, writing "$results/40-dds.json".
# Recorder (wagon_bag record against the Python mcap writer; analyze on a one-hour bag): to be
# added here, writing "$results/50-recorder.json".

echo "== results ($(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //'); medians; JSON in $results)"
"$py" tests/bench/table.py "$results"/[0-9]*.json

#!/usr/bin/env bash
# Benchmark: the paper's PID run in lockstep over DDS (1 ms control period), each run inside its own
# private network namespace (loopback only) with its own ROS_DOMAIN_ID:
#
# - rust:  the three Rust node processes (track_input, pid_controller, wagon_plant);
# - rclpy: the same loop with the controller written in rclpy (tests/bench/rclpy_controller.py,
#          what a Python user would write) in place of pid_controller.
#
# The controller and track_input start first; the plant (wait_for_subscribers: 1, the controller's
# /wagon/state subscription) starts once the controller says it listens, plus 1 s for discovery,
# the same way in both loops. The plant logs its steps per second (wall time from its start to its
# last step) and the lockstep round-trip percentiles; every node its peak resident memory.
# A first, untimed run of the Rust loop with an rclpy observer of /wagon/state (check run) gives
# the Rust loop's coach displacement at every step, which the rclpy loop must reproduce to
# TOLERANCE_M (tests/bench/rows.py check-dds).
#
#   bash tests/bench/dds_lockstep.sh [--quick] [--bin DIR] [--reps N] [SIM_SECONDS]
#
# Default: release build of the workspace, 20 s of sim time, 3 repetitions of each loop
# (interleaved). --quick: 1 s, 1 repetition. --bin DIR: use the node binaries in DIR as they are
# (no build; tests/bench/run.sh --quick passes the debug build tests/run.sh has just made).
# Prints a report, then `key value` lines (for tests/bench/run.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
seconds=20 reps=3 bin=
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) seconds=1 reps=1 ;;
        --bin) bin=$(cd "$2" && pwd); shift ;;
        --reps) reps=$2; shift ;;
        [0-9]*) seconds=$1 ;;
        *) echo "usage: bash tests/bench/dds_lockstep.sh [--quick] [--bin DIR] [--reps N] [SIM_SECONDS]" >&2; exit 2 ;;
    esac
    shift
done
if [ -z "$bin" ]; then
    cargo build --release --workspace --locked -q
    bin=$root/target/release
fi
py=${WAGON_VENV:-$root/.venv}/bin/python
steps=$((seconds * 1000))
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
"$bin/wagon" params paper --run pid | sed "s/duration: 20.0/duration: ${seconds}.0/" > "$out/params.yaml"
grep -q "duration: ${seconds}.0" "$out/params.yaml" || { echo "dds_lockstep.sh: cannot set the duration" >&2; exit 1; }

# One loop in a fresh network namespace: run_loop NAME CONTROLLER(rust|rclpy) OBSERVE(0|1) DOMAIN
run_loop() {
    local dir=$out/$1
    mkdir -p "$dir"
    sed "s/wait_for_subscribers: 0/wait_for_subscribers: $((1 + $3))/" "$out/params.yaml" > "$dir/params.yaml"
    unshare --map-root-user --net sh -c '
        ip link set lo up && ip link set lo multicast on || exit 1
        export ROS_DOMAIN_ID=$1
        bin=$2 dir=$3 controller=$4 observe=$5 py=$6 steps=$7
        ready() { # FILE or LOG PATTERN: wait up to 60 s
            i=0
            while [ $i -lt 600 ]; do
                if [ $# = 1 ]; then [ -e "$1" ] && return 0; else grep -q "$2" "$1" 2>/dev/null && return 0; fi
                sleep 0.1; i=$((i + 1))
            done
            echo "dds_lockstep.sh: $dir: not ready: $*" >&2; return 1
        }
        pids=
        "$bin/track_input" --ros-args --params-file "$dir/params.yaml" > "$dir/track_input.log" 2>&1 &
        pids="$pids $!"
        if [ "$controller" = rust ]; then
            "$bin/pid_controller" --ros-args --params-file "$dir/params.yaml" > "$dir/pid_controller.log" 2>&1 &
            pids="$pids $!"
            ready "$dir/pid_controller.log" "waiting for /coach/accelerometer" || exit 1
        else
            "$py" tests/bench/rclpy_controller.py --steps "$steps" --trace "$dir/trace.json" \
                --ready "$dir/controller.ready" > "$dir/rclpy_controller.log" 2>&1 &
            ctl=$!
            ready "$dir/controller.ready" || exit 1
        fi
        if [ "$observe" = 1 ]; then
            "$py" tests/bench/rclpy_controller.py --observe --steps "$steps" --trace "$dir/trace.json" \
                --ready "$dir/observer.ready" > "$dir/observer.log" 2>&1 &
            ctl=$!
            ready "$dir/observer.ready" || exit 1
        fi
        sleep 1
        "$bin/wagon_plant" --ros-args --params-file "$dir/params.yaml" > "$dir/wagon_plant.log" 2>&1
        status=$?
        if [ -n "${ctl:-}" ]; then wait $ctl || status=$?; fi
        kill -TERM $pids 2>/dev/null; wait $pids
        exit $status
    ' sh "$4" "$bin" "$dir" "$2" "$3" "$py" "$steps" || {
        echo "dds_lockstep.sh: run $1 failed; its logs:" >&2
        tail -n 5 "$dir"/*.log >&2
        exit 1
    }
    local finished rt
    finished=$(grep -h "finished .* steps/s" "$dir/wagon_plant.log" | sed 's/^.*\] //')
    rt=$(grep -h "lockstep round trip" "$dir/wagon_plant.log" | sed 's/^.*µs: //')
    echo "  $1: $finished; round trip µs: $rt"
    if [ "$3" = 0 ]; then # timed runs: keys
        local wall rate
        wall=$(sed -n 's/.* in \([0-9.]*\) s of wall time.*/\1/p' <<< "$finished")
        rate=$(sed -n 's/.* \([0-9]*\) steps\/s.*/\1/p' <<< "$finished")
        {
            echo "${2}_wall_s $wall"
            echo "${2}_steps_per_s $rate"
            sed 's/p50 \([0-9]*\), p90 \([0-9]*\), p99 \([0-9]*\), max \([0-9]*\)/'"${2}"'_p50_us \1\n'"${2}"'_p90_us \2\n'"${2}"'_p99_us \3\n'"${2}"'_max_us \4/' <<< "$rt"
            for n in wagon_plant track_input pid_controller; do
                [ -e "$dir/$n.log" ] || continue
                echo "${2}_${n}_rss_mb $(sed -n 's/.*peak resident memory \([0-9.]*\) MB.*/\1/p' "$dir/$n.log")"
            done
        } >> "$out/keys"
    fi
}

build=$(basename "$bin")
echo "== lockstep over DDS, paper PID run, ${seconds} s of sim time at 1 kHz ($build build in $bin, $(nproc) cores)"
domain=60
run_loop check rust 1 $((domain += 1))
cp "$out/check/trace.json" "$out/rust_trace.json"
for rep in $(seq "$reps"); do
    run_loop "rust-$rep" rust 0 $((domain += 1))
    run_loop "rclpy-$rep" rclpy 0 $((domain += 1))
done
# The traces live in $out, removed on exit: the checks happen here.
"$py" tests/bench/rows.py check-dds "$out/rust_trace.json" "$out"/rclpy-*/trace.json >> "$out/keys"
echo "seconds $seconds"$'\n'"reps $reps"$'\n'"build $build" >> "$out/keys"
echo
cat "$out/keys"

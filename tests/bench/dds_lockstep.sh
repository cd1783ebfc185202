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
# last step, counted from the moment step 0 has its inputs; the start-up before, discovery and
# wait_for_subscribers, is reported apart) and the lockstep round-trip percentiles; every node its
# peak resident memory.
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
# The plant's busy_wait (s) in the busy-waiting loops: longer than any round trip, so the plant
# never sleeps in them, and short enough not to burn a core for long if a peer is gone.
busy=0.01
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

# One loop in a fresh network namespace:
#   run_loop NAME CONTROLLER(rust|rclpy) OBSERVE(0|1) DOMAIN BUSY_WAIT(s) KEY
run_loop() {
    local dir=$out/$1
    mkdir -p "$dir"
    sed "s/wait_for_subscribers: 0/wait_for_subscribers: $((1 + $3))/; s/busy_wait: 0.0/busy_wait: $5/" \
        "$out/params.yaml" > "$dir/params.yaml"
    grep -q "busy_wait: $5" "$dir/params.yaml" || { echo "dds_lockstep.sh: cannot set busy_wait" >&2; exit 1; }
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
    finished=$(grep -h "finished .* steps/s" "$dir/wagon_plant.log" | sed 's/^[^]]*] [^]]*] [^]]*]: //')
    rt=$(grep -h "lockstep round trip" "$dir/wagon_plant.log" | sed 's/^.*µs: //')
    echo "  $1: $finished; round trip µs: $rt"
    if [ "$3" = 0 ]; then # timed runs: keys
        local wall rate startup key=$6
        wall=$(sed -n 's/.* in \([0-9.]*\) s of wall time.*/\1/p' <<< "$finished")
        rate=$(sed -n 's/.* \([0-9]*\) steps\/s.*/\1/p' <<< "$finished")
        startup=$(sed -n 's/.* after a start-up of \([0-9.]*\) s.*/\1/p' <<< "$finished")
        {
            echo "${key}_wall_s $wall"
            echo "${key}_steps_per_s $rate"
            echo "${key}_startup_s $startup"
            sed 's/p50 \([0-9]*\), p90 \([0-9]*\), p99 \([0-9]*\), max \([0-9]*\)/'"${key}"'_p50_us \1\n'"${key}"'_p90_us \2\n'"${key}"'_p99_us \3\n'"${key}"'_max_us \4/' <<< "$rt"
            for n in wagon_plant track_input pid_controller; do
                [ -e "$dir/$n.log" ] || continue
                echo "${key}_${n}_rss_mb $(sed -n 's/.*peak resident memory \([0-9.]*\) MB.*/\1/p' "$dir/$n.log")"
            done
        } >> "$out/keys"
    fi
}

build=$(basename "$bin")
echo "== lockstep over DDS, paper PID run, ${seconds} s of sim time at 1 kHz ($build build in $bin, $(nproc) cores)"
domain=60
# The check run's plant busy-waits and the rclpy loops' sleep: their traces must be equal, so
# busy waiting is checked to change nothing but the timing.
run_loop check rust 1 $((domain += 1)) "$busy" check
cp "$out/check/trace.json" "$out/rust_trace.json"
for rep in $(seq "$reps"); do
    run_loop "rust-$rep" rust 0 $((domain += 1)) 0.0 rust
    run_loop "rclpy-$rep" rclpy 0 $((domain += 1)) 0.0 rclpy
    run_loop "rust-busy-$rep" rust 0 $((domain += 1)) "$busy" rust_busy
    run_loop "rclpy-busy-$rep" rclpy 0 $((domain += 1)) "$busy" rclpy_busy
done
# The traces live in $out, removed on exit: the checks happen here.
"$py" tests/bench/rows.py check-dds "$out/rust_trace.json" "$out"/rclpy-*/trace.json >> "$out/keys"
echo "seconds $seconds"$'\n'"reps $reps"$'\n'"build $build"$'\n'"busy_wait_s $busy" >> "$out/keys"
echo
cat "$out/keys"

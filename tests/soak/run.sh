#!/usr/bin/env bash
# Soak (issue 6, item 6): a long lockstep run with recording, resident memory of every process
# sampled as it runs, and every message of every step checked in the bags afterwards.
#
#   bash tests/soak/run.sh [--full] [SIM_SECONDS] [--keep DIR]
#
#   default   30 s of sim time, debug build (what tests/run.sh runs, via tests/python/test_soak.py;
#             about 1.5 min of wall on a loaded 2-core machine)
#   --full    one hour of sim time (3600 s) at 1 kHz, release build (about 20 min of wall)
#   --keep D  keep the logs, the RSS samples and both bags in D (default: a temporary directory,
#             removed at the end)
#
# What runs, inside a private network namespace with only loopback (no DDS traffic leaves the
# machine): `wagon run` of tests/bench/one_hour.yaml with its duration replaced (the ZN-tuned PID on
# the physical coupling over a random FRA class 4 track at 30 m/s, lockstep at 1 kHz), which starts
# track_input, pid_controller and wagon_plant as processes and records every topic to its bag with
# its monitor; and beside it a standalone `wagon_bag record --all`, started first, so that the
# separate recorder is soaked too. Every few seconds the VmRSS of each of the five processes
# (wagon, track_input, pid_controller, wagon_plant, wagon_bag) is read from /proc/PID/status.
#
# Then tests/soak/check.py reports and checks (exit status 1 on a failure):
#   * memory: each process's RSS growth from the 25 % point of the plant's run to its end is
#     below the bound (SOAK_RSS_BOUND_MB, default 8 MB), stated in MB and MB/hour of wall;
#   * the `wagon run` bag: for every per-step topic one message for every step 0..N (distinct
#     header stamps; duplicates reported), /ride/comfort once per sim second, metadata.yaml counts
#     equal to the messages in the file;
#   * the standalone recorder's bag: the same topics, no step missing from its first message of a
#     topic to the last step (it subscribes when it discovers a publisher, so it can start a few
#     steps late on the plant's topics; how late is reported).
#
# Environment: SOAK_BUILD=0 (do not build first), SOAK_DOMAIN (ROS_DOMAIN_ID, default 117), SOAK_INTERVAL (sampling period in s;
# 2 by default, 5 with --full), SOAK_RSS_BOUND_MB, SOAK_READER_DEPTH (the recorder's
# --reader-depth; 20000, the monitor's depth), SOAK_COMPRESSION (the recorder's --compression; zstd
# with --full, to keep its bag at ~1 GB beside the ~5.3 GB uncompressed bag of `wagon run`, none
# otherwise), WAGON_VENV (Python with mcap and PyYAML; .venv).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"

full=0 seconds="" keep=""
while [ $# -gt 0 ]; do
    case "$1" in
        --full) full=1 ;;
        --keep) keep=$2; shift ;;
        -h|--help) sed -n '2,33p' "$0"; exit 0 ;;
        *) seconds=$1 ;;
    esac
    shift
done
if [ $full = 1 ]; then
    profile=release seconds=${seconds:-3600} interval=${SOAK_INTERVAL:-5} compression=${SOAK_COMPRESSION:-zstd}
else
    profile=debug seconds=${seconds:-30} interval=${SOAK_INTERVAL:-2} compression=${SOAK_COMPRESSION:-none}
fi
domain=${SOAK_DOMAIN:-117}
depth=${SOAK_READER_DEPTH:-20000}
bound=${SOAK_RSS_BOUND_MB:-8}
py=${WAGON_VENV:-$root/.venv}/bin/python

build=(cargo build --locked -q --bins -p launch_scripts -p wagon_bag_cli -p wagon_plant -p track_input -p pid_controller)
[ $profile = release ] && build+=(--release)
# Inside tests/run.sh's namespace there is no network: everything is built already.
[ "${WAGON_NETNS:-0}" = 1 ] && build+=(--offline)
[ "${SOAK_BUILD:-1}" = 0 ] || "${build[@]}"
bin=$root/target/$profile

if [ -n "$keep" ]; then
    mkdir -p "$keep"
    out=$(cd "$keep" && pwd)
    rm -rf "$out/run" "$out/recorder_bag"
else
    out=$(mktemp -d)
    trap 'rm -rf "$out"' EXIT
fi
sed -e "s/^duration: 3600.0/duration: ${seconds}.0/" -e 's/^name: one_hour/name: soak/' \
    tests/bench/one_hour.yaml > "$out/soak.yaml"
grep -q "^duration: ${seconds}.0$" "$out/soak.yaml" || { echo "soak: cannot set the duration" >&2; exit 2; }

echo "== soak: $seconds s of sim time at 1 kHz, lockstep, $profile build, $(nproc) cores; RSS every $interval s; recorder compression $compression"
started=$(date +%s)
set +e
unshare --map-root-user --net sh -c '
    ip link set lo up && ip link set lo multicast on || exit 1
    # No RUST_LOG: the nodes log with their own filters (info, rustdds=warn); RUST_LOG=info adds a line
    # from RustDDS per dropped wake-up on a busy machine (1.7 GB of logs over 1 100 s of sim time once).
    export WAGON_NETNS=1 ROS_DOMAIN_ID=$1
    bin=$2 out=$3 interval=$4 depth=$5 compression=$6
    rss() { # pid -> VmRSS in kB, empty once the process is gone
        sed -n "s/^VmRSS:[[:space:]]*\([0-9]*\) kB/\1/p" /proc/$1/status 2>/dev/null
    }
    sample() { # pid name
        r=$(rss $1)
        [ -n "$r" ] && echo "$(date +%s.%N) $2 $1 $r" >> "$out/rss.tsv"
    }
    : > "$out/rss.tsv"
    "$bin/wagon_bag" record -o "$out/recorder_bag" --all --reader-depth "$depth" --compression "$compression" > "$out/recorder.log" 2>&1 &
    recorder=$!
    sleep 1
    "$bin/wagon" run "$out/soak.yaml" --out "$out/run" > "$out/wagon_run.log" 2>&1 &
    wagon=$!
    while kill -0 $wagon 2>/dev/null; do
        sample $wagon wagon
        sample $recorder wagon_bag
        for c in $(pgrep -P $wagon); do
            sample $c "$(cat /proc/$c/comm 2>/dev/null)"
        done
        sleep "$interval"
    done
    wait $wagon
    status=$?
    # The last messages reach the recorder within milliseconds; give it a second, then SIGINT.
    sleep 1
    sample $recorder wagon_bag
    kill -INT $recorder
    wait $recorder
    rec_status=$?
    [ $rec_status = 0 ] || { echo "soak: wagon_bag record exited with $rec_status" >&2; tail -n 20 "$out/recorder.log" >&2; }
    [ $status = 0 ] || { echo "soak: wagon run exited with $status" >&2; tail -n 30 "$out/wagon_run.log" >&2; }
    [ $status = 0 ] && [ $rec_status = 0 ]
' sh "$domain" "$bin" "$out" "$interval" "$depth" "$compression"
ran=$?
set -e
echo "   wall time $(( $(date +%s) - started )) s"
[ $ran = 0 ] || exit 1
"$py" tests/soak/check.py "$out" --seconds "$seconds" --bound-mb "$bound" --json "$out/check.json"

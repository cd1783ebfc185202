#!/usr/bin/env bash
# Benchmark of the bags (issues 4 and 7), against what a Python user would use:
#
# 1. recorder: `wagon_bag record` of small messages (rosgraph_msgs/msg/Clock, 12 bytes) that a
#    reliable publisher (wagon_bag/transport/examples/flood_publisher.rs) sends at a fixed rate (100 000 /s)
#    and then as fast as it can, inside a private network namespace (own ROS_DOMAIN_ID); every
#    message must be in the bag, once, in order (checked from the bag itself), and the recorder's
#    peak resident memory is reported. Against it: the Python `mcap` writer writing the same
#    messages (the same 12-byte CDR payloads, as many as the unpaced run) to an MCAP file, in
#    process, with no DDS in the loop (tests/bench/python_bags.py write);
# 2. analyze: `wagon_bag analyze` of a one-hour, 1 kHz bag of the wagon topics (written by
#    `wagon simulate tests/bench/one_hour.yaml --bag`, zstd chunks; 25.2 million messages):
#    wall and CPU time (median of the runs) and peak resident memory; against it
#    `wagon_analysis.read_bag` of /coach/accelerometer plus pandas computing the coach's peak and
#    RMS acceleration (tests/bench/python_bags.py read-bag), which must equal analyze's figures:
#    the whole topic by the Rust reader, its one column `linear_acceleration.z`, and the whole
#    topic by the reference reader in pure Python.
#
#   bash tests/bench/bags.sh [--quick] [--bin DIR]
#
# --quick: 20 000 messages, a one-minute bag, 1 run. --bin DIR: use the binaries in DIR (and
# DIR/examples/flood_publisher) as they are, no build (tests/bench/run.sh --quick passes the debug
# build that tests/run.sh has just made); default: a release build.
# Prints `key value` lines (for tests/bench/run.sh) after a human-readable report.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
quick=0 bin=
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1 ;;
        --bin) bin=$(cd "$2" && pwd); shift ;;
        *) echo "usage: bash tests/bench/bags.sh [--quick] [--bin DIR]" >&2; exit 2 ;;
    esac
    shift
done
if [ $quick = 1 ]; then
    count=20000 unpaced_count=20000 hours_yaml=minute runs=1 py_reps=1
else
    count=2000000 unpaced_count=1000000 hours_yaml=hour runs=3 py_reps=3
fi
if [ -z "$bin" ]; then
    cargo build --release --locked -q -p wagon_bag_cli -p wagon_bag_transport -p launch_scripts --bins --examples
    bin=$root/target/release
fi
py=${WAGON_VENV:-$root/.venv}/bin/python
# The one-hour bag is about 1 GB: in $TMPDIR, removed on exit whatever happens.
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "build $(basename "$bin")" > "$out/keys"

# --- 1. recorder ---------------------------------------------------------------------------
record_once() { # rate count name domain
    unshare --map-root-user --net sh -c '
        ip link set lo up && ip link set lo multicast on || exit 1
        bin=$1 rate=$2 count=$3 bag=$4 log=$5
        export ROS_DOMAIN_ID=$6 RUST_LOG=warn
        /usr/bin/time -f "peak_rss_kib %M" -o "$log.rss" "$bin/wagon_bag" record -o "$bag" --topics /bench/flood > "$log" 2>&1 &
        timer=$!
        "$bin/examples/flood_publisher" --count "$count" --rate "$rate" > "$log.pub" || exit 1
        # SIGINT to the recorder (the child of `time`; the PID namespace is the host'"'"'s).
        pkill -INT -P $timer
        wait $timer
    ' sh "$bin" "$1" "$2" "$out/$3" "$out/$3.log" "$4"
    "$py" - "$out/$3" "$2" "$out/$3.log.pub" "$out/$3.log.rss" "$3" <<'EOF'
import glob, json, struct, sys
from mcap.reader import make_reader
bag, count, pub, rss, name = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
published = json.load(open(pub))
stamps = []
with open(glob.glob(bag + "/*.mcap")[0], "rb") as f:
    for _, _, m in make_reader(f).iter_messages(log_time_order=False):
        sec, nsec = struct.unpack_from("<iI", m.data, 4)
        stamps.append(sec * 1_000_000_000 + nsec)
in_order = stamps == list(range(count))
kib = int(open(rss).read().split()[-1])
print(f"  {name}: published {published['published']} at {published['rate']:.0f} msg/s; "
      f"recorded {len(stamps)}, {'every one once, in order' if in_order else 'LOST OR REORDERED'}; "
      f"recorder peak RSS {kib / 1024:.1f} MiB")
print(f"{name}_rate {published['rate']:.0f}", file=sys.stderr)
print(f"{name}_recorded {len(stamps)}", file=sys.stderr)
print(f"{name}_rss_mib {kib / 1024:.1f}", file=sys.stderr)
print(f"{name}_count {count}", file=sys.stderr)
print(f"{name}_no_loss {int(in_order)}", file=sys.stderr)
sys.exit(0 if in_order else 1)
EOF
}
echo "== recorder: wagon_bag record of rosgraph_msgs/msg/Clock over DDS (reliable, loopback)"
record_once 100000 "$count" paced 93 2>> "$out/keys"
record_once 0 "$unpaced_count" unpaced 94 2>> "$out/keys"
echo "== the Python mcap writer, the same $unpaced_count messages, in process (no DDS)"
"$py" tests/bench/python_bags.py write --count "$unpaced_count" --reps "$py_reps" --dir "$out" >> "$out/keys"

# --- 2. analyze ----------------------------------------------------------------------------
scenario=tests/bench/one_hour.yaml
if [ $quick = 1 ]; then
    sed 's/^duration: 3600.0/duration: 60.0/' "$scenario" > "$out/one_minute.yaml"
    scenario=$out/one_minute.yaml
fi
"$bin/wagon" simulate "$scenario" --bag "$out/analyze" --bag-compression zstd > /dev/null 2>&1
bag=$out/analyze/pid/bag
messages=$("$bin/wagon_bag" info "$bag" | awk '/^Messages:/ {print $2}')
size=$(du -m "$bag" | cut -f1)
echo "== analyze: wagon_bag analyze of a one-$hours_yaml, 1 kHz bag ($messages messages, $size MiB zstd)"
times=()
for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %U %S %M" -o "$out/analyze.time" "$bin/wagon_bag" analyze "$bag" --json > "$out/analyze.json"
    times+=("$(cat "$out/analyze.time")")
done
printf '%s\n' "${times[@]}" | sort -n | awk -v runs="$runs" '
    { t[NR] = $1; c[NR] = $2 + $3; m[NR] = $4 }
    END {
        mid = int((NR + 1) / 2)
        printf "  wagon_bag analyze: wall %.2f s, CPU %.2f s (median of %d), peak RSS %.0f MiB\n", t[mid], c[mid], runs, m[mid] / 1024
        printf "analyze_seconds %.2f\nanalyze_cpu_s %.2f\nanalyze_rss_mib %.0f\nanalyze_runs %d\n", t[mid], c[mid], m[mid] / 1024, runs > "/dev/stderr"
    }' 2>> "$out/keys"
"$py" -c '
import json, sys
coach = json.load(open(sys.argv[1]))["runs"][0]["bodies"]["coach"]
print("analyze_coach_peak", repr(coach["peak_acceleration"]))
print("analyze_coach_rms", repr(coach["rms_acceleration"]))
' "$out/analyze.json" >> "$out/keys"
# Python: one run each (the reference reader is the slow side), timed as a whole process like
# analyze.
for variant in "rust_read_bag:" "rust_read_column:--column" "py_read_bag:--reader python"; do
    key=${variant%%:*}
    read -r -a flags <<< "${variant#*:}"
    /usr/bin/time -f "%e %U %S %M" -o "$out/$key.time" \
        "$py" tests/bench/python_bags.py read-bag "$bag" --key "$key" ${flags[@]+"${flags[@]}"} > "$out/$key.keys"
    cat "$out/$key.keys" >> "$out/keys"
    read -r wall user sys rss < "$out/$key.time"
    awk -v k="$key" -v w="$wall" -v u="$user" -v s="$sys" -v m="$rss" 'BEGIN {
        printf "  %s + pandas: wall %.2f s, CPU %.2f s (1 run), peak RSS %.0f MiB\n", k, w, u + s, m / 1024
        printf "%s_seconds %.2f\n%s_cpu_s %.2f\n%s_rss_mib %.0f\n", k, w, k, u + s, k, m / 1024 > "/dev/stderr"
    }' 2>> "$out/keys"
done
echo "analyze_messages $messages" >> "$out/keys"
echo "analyze_bag one-$hours_yaml, $size MiB zstd" >> "$out/keys"
echo
cat "$out/keys"

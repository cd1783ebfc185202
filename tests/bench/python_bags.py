"""The Python baselines of the bag benchmark (tests/bench/bags.sh): what a Python user would use.

write:    the Python `mcap` writer writing the messages `wagon_bag record` records in bags.sh: N
          rosgraph_msgs/msg/Clock messages, 12 bytes of CDR each (message i stamped i ns), one
          topic, to an MCAP file, uncompressed chunks of 768 KiB (wagon_bag record's defaults).
          In process: no DDS in the loop (the recorder gets its messages over DDS from another
          process). Two ways: `mcap.writer.Writer.add_message` of the ready CDR bytes (what the
          recorder does with the bytes DDS hands it), and `mcap_ros2.writer.Writer.write_message`
          of a dict (mcap-ros2-support serialises each message). Prints `key value` lines.

              python python_bags.py write --count N --reps R --dir TMPDIR

read-bag: `wagon_analysis.read_bag` of a bag's /coach/accelerometer plus pandas: peak |a| and
          RMS a of the coach acceleration, the two coach-acceleration figures of `wagon_bag
          analyze`: the whole topic by the Rust reader (the default), the one column
          `linear_acceleration.z` (`--column`), or by the reference reader in pure Python
          (`--reader python`). Timed from outside, as a whole process (bags.sh uses
          /usr/bin/time), like `wagon_bag analyze`. Prints `KEY_messages`, `KEY_peak`, `KEY_rms`.

              python python_bags.py read-bag BAG [--reader rust|python] [--column] [--key KEY]
"""

import argparse
import os
import statistics
import struct
import sys
import time

TOPIC = "/bench/flood"
CLOCK_MSGDEF = (
    "builtin_interfaces/Time clock\n" + "=" * 80 + "\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)
CHUNK_SIZE = 786432  # wagon_bag record --chunk-size default
CDR_LE = b"\x00\x01\x00\x00"


def clock_cdr(i):
    """The bytes wagon_ros serialises for Clock { clock: Time::from_nanos(i) } (flood_publisher)."""
    return CDR_LE + struct.pack("<iI", i // 1_000_000_000, i % 1_000_000_000)


def write_raw(path, count):
    from mcap.writer import CompressionType, Writer

    payloads = [clock_cdr(i) for i in range(count)]  # ready bytes, as DDS hands them to a recorder
    t0, c0 = time.perf_counter(), time.process_time()
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=CHUNK_SIZE, compression=CompressionType.NONE)
        w.start(profile="ros2", library="python mcap")
        schema = w.register_schema("rosgraph_msgs/msg/Clock", "ros2msg", CLOCK_MSGDEF.encode())
        channel = w.register_channel(TOPIC, "cdr", schema)
        for i, data in enumerate(payloads):
            w.add_message(channel, log_time=i, data=data, publish_time=i, sequence=i)
        w.finish()
    return time.perf_counter() - t0, time.process_time() - c0


def write_ros2(path, count):
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    t0, c0 = time.perf_counter(), time.process_time()
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=CHUNK_SIZE, compression=CompressionType.NONE)
        schema = w.register_msgdef("rosgraph_msgs/msg/Clock", CLOCK_MSGDEF)
        for i in range(count):
            w.write_message(TOPIC, schema, {"clock": {"sec": i // 1_000_000_000, "nanosec": i % 1_000_000_000}},
                            log_time=i, publish_time=i, sequence=i)
        w.finish()
    return time.perf_counter() - t0, time.process_time() - c0


def check(path, count):
    """Every message in the file, in order, with the recorder's 12 bytes."""
    from mcap.reader import make_reader

    n = 0
    with open(path, "rb") as f:
        for _, _, m in make_reader(f).iter_messages(log_time_order=False):
            if m.data != clock_cdr(n):
                sys.exit(f"python_bags.py: {path}: message {n} is {m.data!r}, expected {clock_cdr(n)!r}")
            n += 1
    if n != count:
        sys.exit(f"python_bags.py: {path}: {n} messages, expected {count}")


def cmd_write(args):
    import mcap

    path = os.path.join(args.dir, "python_writer.mcap")
    for name, fn in (("py_mcap_raw", write_raw), ("py_mcap_ros2", write_ros2)):
        walls, cpus = [], []
        for _ in range(args.reps):
            wall, cpu = fn(path, args.count)
            walls.append(wall)
            cpus.append(cpu)
        check(path, args.count)
        os.remove(path)
        wall, cpu = statistics.median(walls), statistics.median(cpus)
        print(f"  {name}: {args.count} messages in {wall:.3f} s ({args.count / wall:.0f} msg/s; CPU {cpu:.3f} s), "
              f"median of {args.reps}", file=sys.stderr)
        print(f"{name}_seconds {wall:.4f}\n{name}_cpu_s {cpu:.4f}\n{name}_reps {args.reps}")
    print(f"py_write_count {args.count}")
    print(f"version_mcap {getattr(mcap, '__version__', '?')}")


def cmd_read_bag(args):
    from wagon_analysis import read_bag
    from wagon_analysis.names import COACH_ACCELEROMETER

    z = "linear_acceleration.z"
    columns = [z] if args.column else None
    frames = read_bag(args.bag, topics=[COACH_ACCELEROMETER], columns=columns, reader=args.reader)
    a = frames[COACH_ACCELEROMETER][z]
    peak = float(a.abs().max())
    rms = float((a ** 2).mean() ** 0.5)
    print(f"{args.key}_messages {len(a)}\n{args.key}_peak {peak!r}\n{args.key}_rms {rms!r}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    w = sub.add_parser("write")
    w.add_argument("--count", type=int, required=True)
    w.add_argument("--reps", type=int, default=1)
    w.add_argument("--dir", required=True)
    r = sub.add_parser("read-bag")
    r.add_argument("bag")
    r.add_argument("--reader", choices=["rust", "python"], default="rust")
    r.add_argument("--column", action="store_true", help="read linear_acceleration.z only")
    r.add_argument("--key", default="read_bag", help="prefix of the printed keys")
    args = ap.parse_args()
    {"write": cmd_write, "read-bag": cmd_read_bag}[args.cmd](args)


if __name__ == "__main__":
    main()

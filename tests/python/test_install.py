"""`wagon install --prefix DIR` (issue 17, item 1) with the stock ros2 CLI.

The `ros2` command here is ros2cli with its `pkg` and `run` verbs, installed into the test venv from
their sources (tests/ros2cli/, see its README): what a ROS user types, not a stand-in. Everything
goes through DIR/setup.sh as a user's shell would, so the test also checks what setup.sh exports.
"""

import os
import re
import signal
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from wagon_analysis.names import PID_CONTROLLER, TRACK_INPUT, WAGON_PLANT
from wagon_testlib import DISCOVERY_S, ROOT, binary, new_domain, short_paper_scenario

ROS2 = str(Path(sys.executable).parent / "ros2")
NODES = (WAGON_PLANT, TRACK_INPUT, PID_CONTROLLER)


@pytest.fixture(scope="module")
def prefix(tmp_path_factory):
    prefix = tmp_path_factory.mktemp("install") / "prefix"
    subprocess.run([binary("wagon"), "install", "--prefix", str(prefix)], check=True, capture_output=True, timeout=60)
    return prefix


def after_setup_sh(prefix, command, **env):
    """The argv and environment that run `command` in sh after `. PREFIX/setup.sh`, with no
    AMENT_PREFIX_PATH or WAGON_BIN_DIR of the test's own and the venv's bin on PATH, as an activated
    venv has it; `env` added."""
    full_env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "WAGON_BIN_DIR")}
    full_env["PATH"] = f"{Path(sys.executable).parent}:{full_env.get('PATH', '')}"
    full_env.update(env)
    return ["sh", "-c", f'. "{prefix}/setup.sh" && exec "$@"', "sh", *command], full_env


def sourced(prefix, command, timeout):
    argv, env = after_setup_sh(prefix, command)
    return subprocess.run(argv, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.mark.no_dds
def test_ros2_pkg_finds_the_installed_packages(prefix):
    listed = sourced(prefix, [ROS2, "pkg", "executables"], timeout=60)
    assert listed.returncode == 0, listed.stderr
    pairs = set(listed.stdout.split("\n"))
    for node in NODES:
        assert f"{node} {node}" in pairs, listed.stdout
    assert "launch_scripts wagon" in pairs, listed.stdout
    one = sourced(prefix, [ROS2, "pkg", "executables", WAGON_PLANT], timeout=60)
    assert one.stdout.split() == [WAGON_PLANT, WAGON_PLANT], one.stdout + one.stderr
    where = sourced(prefix, [ROS2, "pkg", "prefix", PID_CONTROLLER], timeout=60)
    assert Path(where.stdout.strip()) == prefix.resolve(), where.stdout + where.stderr
    xml = sourced(prefix, [ROS2, "pkg", "xml", TRACK_INPUT], timeout=60)
    assert xml.returncode == 0, xml.stderr
    package = ET.fromstring(xml.stdout)
    assert package.findtext("name") == TRACK_INPUT
    version = subprocess.run([binary("wagon"), "--version"], capture_output=True, text=True, check=True)
    assert version.stdout.split() == ["wagon", package.findtext("version")]
    assert "rosgraph_msgs" in [d.text for d in package.findall("exec_depend")]


@pytest.mark.no_dds
def test_ros2_run_answers_help_of_an_installed_node(prefix):
    shown = sourced(prefix, [ROS2, "run", PID_CONTROLLER, PID_CONTROLLER, "--help"], timeout=60)
    assert shown.returncode == 0, shown.stderr
    assert "Usage: pid_controller" in shown.stdout
    assert "kp" in shown.stdout, shown.stdout


@pytest.mark.no_dds
def test_setup_sh_puts_wagon_on_the_path(prefix):
    which = sourced(prefix, ["sh", "-c", "command -v wagon"], timeout=60)
    assert Path(which.stdout.strip()) == prefix.resolve() / "bin" / "wagon", which.stdout + which.stderr


def test_ros2_run_starts_an_installed_node(prefix, peer):
    """`ros2 run` starts the installed track_input, renamed on the command line; rclpy sees it."""
    renamed = "installed_track"
    command = [ROS2, "run", TRACK_INPUT, TRACK_INPUT, "--ros-args", "-r", f"__node:={renamed}"]
    argv, env = after_setup_sh(prefix, command, ROS_DOMAIN_ID=str(peer.domain))
    # A session of its own, so that Ctrl-C can be sent as a terminal sends it: to the whole group
    # (ros2 run waits for its child, which gets the SIGINT too).
    proc = subprocess.Popen(
        argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True
    )
    try:
        seen = set()

        def found():
            seen.update(n for n, _ in peer.node.get_node_names_and_namespaces())
            return renamed in seen

        assert peer.spin_until(found, DISCOVERY_S), f"rclpy sees {sorted(seen)}"
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out


def test_installed_wagon_runs_the_installed_nodes(prefix, tmp_path):
    """`wagon run` from the install finds the nodes in PREFIX/lib/<node>/, not in a target dir."""
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump(short_paper_scenario(duration=0.5)))
    out = tmp_path / "out"
    ran = sourced(prefix, ["wagon", "run", str(scenario), "--out", str(out), "--no-record"], timeout=600)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    log = (out / "run" / f"{WAGON_PLANT}.log").read_text()
    assert f"starting {prefix.resolve()}/lib/{WAGON_PLANT}/{WAGON_PLANT}" in log, log[:500]


LAUNCH = """
import sys

from launch import LaunchService
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource

# argv: the launch file, then its arguments as `ros2 launch` takes them (name:=value).
service = LaunchService()
source = PythonLaunchDescriptionSource(sys.argv[1])
arguments = [tuple(a.split(":=", 1)) for a in sys.argv[2:]]
service.include_launch_description(IncludeLaunchDescription(source, launch_arguments=arguments))
sys.exit(service.run())
"""


@pytest.mark.parametrize("where", ["installed", "repository"])
def test_the_launch_file_runs_the_three_nodes(prefix, tmp_path, where):
    """The launch file, run as `ros2 launch launch_scripts wagon.launch.py params_file:=…` runs it
    (through launch's LaunchService, which `ros2 launch` drives): installed, with the installed
    nodes (the only ones it can find: PREFIX has no target/); in the repository, with bin_dir:=
    the build's. The plant runs to its end, then the others are stopped, every process finishing
    cleanly."""
    scenario = tmp_path / "short.yaml"
    scenario.write_text(yaml.safe_dump(short_paper_scenario(duration=0.5)))
    wagon_params = subprocess.run(
        [binary("wagon"), "params", str(scenario)], capture_output=True, text=True, check=True
    )
    params = tmp_path / "params.yaml"
    params.write_text(wagon_params.stdout)
    if where == "installed":
        launch = [prefix / "share" / "launch_scripts" / "launch" / "wagon.launch.py"]
    else:
        launch = [ROOT / "launch_scripts" / "launch" / "wagon.launch.py", f"bin_dir:={Path(binary('wagon')).parent}"]
    argv, env = after_setup_sh(
        prefix,
        [sys.executable, "-c", LAUNCH, *map(str, launch), f"params_file:={params}"],
        ROS_DOMAIN_ID=str(new_domain()),
        ROS_LOG_DIR=str(tmp_path / "ros_log"),
    )
    ran = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=600)
    out = ran.stdout + ran.stderr
    assert ran.returncode == 0, out
    for node in NODES:
        assert re.search(rf"\[INFO\] \[{node}-\d+\]: process has finished cleanly", out), out
    assert "finished 0.5 s of sim time" in out, out

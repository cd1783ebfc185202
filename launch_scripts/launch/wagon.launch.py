"""ROS 2 launch file: the three wagon nodes as separate processes with one params file.

    ros2 launch launch_scripts wagon.launch.py params_file:=my_params.yaml    # after wagon install
    ros2 launch launch_scripts/launch/wagon.launch.py params_file:=my_params.yaml \
        [bin_dir:=target/release]                                             # in the repository

Every node reads its own section of the rcl params file (`/track_input`, `/wagon_plant`,
`/pid_controller`, or `/**` for all) through the standard `--ros-args --params-file`.
`wagon run SCENARIO --out DIR` writes such a file for each run as DIR/<run>/params.yaml.

The nodes are started with ExecuteProcess, not launch_ros's Node: launch_ros needs
composition_interfaces, which has no wheel on PyPI, so a Node-based file could not be tested here
(tests/python/test_install.py runs this one). The executables are found in the install prefix
(`wagon install --prefix DIR` puts this file in DIR/share/launch_scripts/launch/ and the nodes in
DIR/lib/<node>/), else in the repository's target/release, or in `bin_dir` when it is given.
"""

import os

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    ExecuteProcess,
    OpaqueFunction,
    RegisterEventHandler,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_PARAMS = os.path.join(HERE, "wagon_paper_pid.params.yaml")
# Installed, this file is PREFIX/share/launch_scripts/launch/wagon.launch.py.
PREFIX = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
NODES = ("track_input", "pid_controller", "wagon_plant")


def executable(name, bin_dir):
    if bin_dir:
        return os.path.join(bin_dir, name)
    installed = os.path.join(PREFIX, "lib", name, name)
    if os.path.isfile(installed):
        return installed
    return os.path.normpath(os.path.join(HERE, "..", "..", "target", "release", name))


def nodes(context):
    bin_dir = LaunchConfiguration("bin_dir").perform(context)
    params = LaunchConfiguration("params_file").perform(context)
    processes = {
        name: ExecuteProcess(
            cmd=[executable(name, bin_dir), "--ros-args", "--params-file", params],
            name=name,
            output="screen",
        )
        for name in NODES
    }
    plant = processes["wagon_plant"]
    # The plant ends after its duration of sim time; then stop the others.
    stop = RegisterEventHandler(OnProcessExit(target_action=plant, on_exit=[EmitEvent(event=Shutdown())]))
    return [*processes.values(), stop]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "bin_dir",
                default_value="",
                description="directory of the node executables (default: the install prefix's, or target/release)",
            ),
            DeclareLaunchArgument(
                "params_file", default_value=DEFAULT_PARAMS, description="rcl params file for the three nodes"
            ),
            OpaqueFunction(function=nodes),
        ]
    )

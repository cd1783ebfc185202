"""The wagon's names and the paper's gains, spelt once for all the Python code of the project.

Topic names and types, the history depth of every topic, the ``sensor_msgs/JointState`` names of
the bodies (``/wagon/state``) and wheels (``/track/irregularity``), the default node names, and the
paper's Ziegler-Nichols PID gains.

The Rust side is the source of truth; this module is a copy of it for Python:

* topics, their depth and the node names: ``wagon_ros/src/topics.rs`` until now, moving to the
  DDS-free crate ``wagon_msgs`` (``wagon_msgs/src/topics.rs``: ``CLOCK`` ... ``DIAGNOSTICS``,
  ``ALL_TOPICS``, ``TOPIC_DEPTH``, ``node_names``); the type names from its ``ros_message!`` list;
* body and wheel names: ``BODY_NAMES`` and ``WHEEL_NAMES`` (``wagon_plant``, re-exported by the
  topics module);
* the paper's gains: ``PAPER_GAINS`` of the PID controller node and of ``wagon_bench``, and the
  ``pid`` run of the paper scenario (``launch_scripts/scenarios/paper.yaml``).

``tests/python/test_names.py`` reads those Rust constants from the source, wherever the crates
are, and checks every value here against them: a change on the Rust side not made here fails it.

This module imports nothing (no rclpy, no pandas), so that test peers and benchmark scripts can
use it (``import wagon_analysis`` itself loads its submodules on first use).
"""

from typing import NamedTuple

# ---- topics (the Rust consts of the same names)

CLOCK = "/clock"
TRACK_IRREGULARITY = "/track/irregularity"
WAGON_STATE = "/wagon/state"
COACH_ACCELEROMETER = "/coach/accelerometer"
BOGIE_ACCELEROMETER = "/bogie/accelerometer"
ACTUATOR_FORCE_COMMAND = "/actuator/force_command"
ACTUATOR_FORCE = "/actuator/force"
RIDE_COMFORT = "/ride/comfort"
DIAGNOSTICS = "/diagnostics"

# Every wagon topic (ALL_TOPICS, in its order) -> its ROS type. /diagnostics is not one of them
# (`wagon run` does not record it): it is the standard ROS diagnostics topic, in TOPIC_TYPES.
TOPICS = {
    CLOCK: "rosgraph_msgs/msg/Clock",
    TRACK_IRREGULARITY: "sensor_msgs/msg/JointState",
    WAGON_STATE: "sensor_msgs/msg/JointState",
    COACH_ACCELEROMETER: "sensor_msgs/msg/Imu",
    BOGIE_ACCELEROMETER: "sensor_msgs/msg/Imu",
    ACTUATOR_FORCE_COMMAND: "geometry_msgs/msg/WrenchStamped",
    ACTUATOR_FORCE: "geometry_msgs/msg/WrenchStamped",
    RIDE_COMFORT: "diagnostic_msgs/msg/DiagnosticArray",
}
# Every topic a wagon node publishes or takes -> its ROS type.
TOPIC_TYPES = {**TOPICS, DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray"}

# History depth of every wagon topic, readers and writers (reliable, volatile, keep-last).
TOPIC_DEPTH = 100

# ---- JointState names

COACH = "coach"
BOGIE = "bogie"
# /track/irregularity's names: the wheels, in the model's order (x3..x6).
WHEEL_NAMES = ("wheel_11", "wheel_12", "wheel_21", "wheel_22")
# /wagon/state's names: coach, bogie, then the wheels (the model's state order).
BODY_NAMES = (COACH, BOGIE, *WHEEL_NAMES)
# The bodies with an accelerometer, and its topic.
ACCELEROMETERS = {COACH: COACH_ACCELEROMETER, BOGIE: BOGIE_ACCELEROMETER}

# ---- the two-bogie coach (model: two_bogie; wagon_msgs/src/two_bogie.rs, docs/DESIGN.md section 4)

# The floor accelerometers above the front bogie, at the centre and above the rear bogie
# (FLOOR_POINT_NAMES order), and their frames.
FLOOR_POINT_NAMES = ("front", "centre", "rear")
CAR_BODY_ACCELEROMETERS = (
    "/car_body/front/accelerometer",
    "/car_body/centre/accelerometer",
    "/car_body/rear/accelerometer",
)
CAR_BODY_FRAMES = ("car_body_front", "car_body_centre", "car_body_rear")
# Each bogie's accelerometer, front then rear; the bogies' frames (also the actuators').
BOGIE_ACCELEROMETERS = ("/bogie_front/accelerometer", "/bogie_rear/accelerometer")
BOGIE_FRAMES = ("bogie_front", "bogie_rear")
# One geometry_msgs/WrenchStamped topic per actuator (force.z), front then rear.
ACTUATOR_FORCE_COMMANDS = ("/actuator/front/force_command", "/actuator/rear/force_command")
ACTUATOR_FORCES = ("/actuator/front/force", "/actuator/rear/force")
# Every topic of a two-bogie run (TWO_BOGIE_TOPICS, in its order) -> its ROS type.
TWO_BOGIE_TOPICS = {
    CLOCK: TOPICS[CLOCK],
    TRACK_IRREGULARITY: TOPICS[TRACK_IRREGULARITY],
    WAGON_STATE: TOPICS[WAGON_STATE],
    **dict.fromkeys(CAR_BODY_ACCELEROMETERS, TOPICS[COACH_ACCELEROMETER]),
    **dict.fromkeys(BOGIE_ACCELEROMETERS, TOPICS[BOGIE_ACCELEROMETER]),
    **dict.fromkeys(ACTUATOR_FORCE_COMMANDS, TOPICS[ACTUATOR_FORCE_COMMAND]),
    **dict.fromkeys(ACTUATOR_FORCES, TOPICS[ACTUATOR_FORCE]),
    RIDE_COMFORT: TOPICS[RIDE_COMFORT],
}
# /wagon/state's names of the rigid coach (RIGID_DOF_NAMES; pitch in rad), and with the car body's
# first bending mode (FLEXIBLE_DOF_NAMES); /track/irregularity's are the wheelsets'.
FLEXIBLE_DOF_NAMES = (
    "car_body_bounce",
    "car_body_pitch",
    "car_body_bending",
    "bogie_front_bounce",
    "bogie_front_pitch",
    "bogie_rear_bounce",
    "bogie_rear_pitch",
    "wheelset_1",
    "wheelset_2",
    "wheelset_3",
    "wheelset_4",
)
BENDING_DOF_INDEX = 2
RIGID_DOF_NAMES = FLEXIBLE_DOF_NAMES[:BENDING_DOF_INDEX] + FLEXIBLE_DOF_NAMES[BENDING_DOF_INDEX + 1 :]
WHEELSET_NAMES = RIGID_DOF_NAMES[-4:]

# ---- default node names (node_names)

TRACK_INPUT = "track_input"
WAGON_PLANT = "wagon_plant"
PID_CONTROLLER = "pid_controller"
WAGON_RECORDER = "wagon_recorder"
WAGON_PLAYER = "wagon_player"
NODE_NAMES = (TRACK_INPUT, WAGON_PLANT, PID_CONTROLLER, WAGON_RECORDER, WAGON_PLAYER)

# ---- the paper's gains


class PidGains(NamedTuple):
    """Kp, Ki, Kd of a PID (per m of coach displacement error); unpacks as ``kp, ki, kd``."""

    kp: float
    ki: float
    kd: float


# The paper's Ziegler-Nichols gains (chapter 6), as the PID controller's default parameters.
PAPER_GAINS = PidGains(kp=269.4, ki=4397.47, kd=4.1263)

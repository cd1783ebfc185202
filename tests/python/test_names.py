"""wagon_analysis.names and the tests' shared constants against the Rust side, the source of truth.

No DDS and no build (it runs outside the network namespace too: ``no_dds``): the Rust constants
are read from the source. Each is looked for by its name in every ``*.rs`` file of the checkout
(outside target/, vendor/ and hidden folders), so that the test follows the crates when they move
(the topics from wagon_ros to wagon_msgs); a constant defined in several crates (``BODY_NAMES``,
``PAPER_GAINS``, ...) must have the same value in each. The paper scenario is the YAML file the
Rust code includes as ``PAPER_YAML``.

The last test checks that no other Python file spells a topic name or a gain again.
"""

import ast
import functools
import os
import re
from pathlib import Path

import pytest
import yaml

from wagon_analysis import names
from wagon_testlib import PAPER_DURATION_S, PAPER_STEPS, PERIOD_NS, ROOT

pytestmark = pytest.mark.no_dds

SKIPPED_DIRS = {"target", "vendor", "node_modules", "__pycache__"}

# Comments, and the literals that may hold what looks like one (kept as they are).
_RUST_TOKEN = re.compile(
    r"""(?P<comment>//[^\n]*|/\*.*?\*/)
      | r(?P<hashes>\#*)".*?"(?P=hashes)
      | "(?:\\.|[^"\\])*"
      | '(?:\\.|[^'\\\n])'""",
    re.S | re.X,
)
_NUMBER = r"[-+]?\d[\d_]*(?:\.[\d_]*)?(?:[eE][-+]?\d+)?(?:_?f64)?"


def _float(text):
    return float(re.sub(r"_?f64$", "", text).replace("_", ""))


@functools.cache
def rust_sources() -> dict[Path, str]:
    """Every Rust source file of the checkout, comments removed."""
    out = {}
    for top, dirs, files in os.walk(ROOT):
        dirs[:] = sorted(d for d in dirs if d not in SKIPPED_DIRS and not d.startswith("."))
        for f in sorted(files):
            if f.endswith(".rs"):
                path = Path(top) / f
                text = path.read_text(errors="replace")
                out[path] = _RUST_TOKEN.sub(lambda m: "" if m.group("comment") else m.group(0), text)
    assert out, f"no Rust source under {ROOT}"
    return out


def rel(path):
    return path.relative_to(ROOT)


def definitions(name, type_pattern=r"[^=]+?") -> list[tuple[Path, str]]:
    """(file, expression) of every ``const NAME: TYPE = EXPRESSION;`` (TYPE matching ``type_pattern``)."""
    pattern = re.compile(rf"\bconst\s+{name}\s*:\s*(?:{type_pattern})\s*=\s*(?P<expr>[^;]+);")
    return [(path, m.group("expr").strip()) for path, text in rust_sources().items() for m in pattern.finditer(text)]


def is_alias(expr):
    """``other_crate::NAME``: a re-export, checked where it is defined."""
    return re.fullmatch(r"(?:[A-Za-z_]\w*::)*[A-Za-z_]\w*", expr) is not None


def the_one(name, values: dict):
    """The value of a constant that several files define: they must agree."""
    assert values, f"no definition of {name} in the Rust sources under {ROOT} (was it renamed?)"
    distinct = {repr(v) for v in values.values()}
    assert len(distinct) == 1, f"{name} differs between crates: " + ", ".join(
        f"{rel(p)}: {v}" for p, v in values.items()
    )
    return next(iter(values.values()))


@functools.cache
def string_array(name) -> tuple[str, ...]:
    """A ``[&str; N]`` constant; elements are string literals or ``OTHER[i]`` of another one."""
    values = {}
    for path, expr in definitions(name):
        if is_alias(expr):
            continue
        body = re.fullmatch(r"\[(.*)\]", expr, re.S)
        assert body, f"{rel(path)}: {name} = {expr}: not an array"
        items = []
        for item in (i.strip() for i in body.group(1).split(",")):
            if not item:
                continue
            literal = re.fullmatch(r'"([^"\\]*)"', item)
            index = re.fullmatch(r"(?:\w+::)*(\w+)\s*\[\s*(\d+)\s*\]", item)
            if literal:
                items.append(literal.group(1))
            elif index:
                items.append(string_array(index.group(1))[int(index.group(2))])
            else:
                raise AssertionError(f"{rel(path)}: {name}: cannot read the element {item!r}")
        values[path] = tuple(items)
    return the_one(name, values)


def scalar(name, rust_type, required=True):
    """A numeric constant (``const NAME: f64 = 1e-3;``, ``usize``), or None if it is defined nowhere
    and not ``required``."""
    values = {}
    pattern = _NUMBER if rust_type == "f64" else r"[\d_]+"
    for path, expr in definitions(name, rust_type):
        if is_alias(expr):
            continue
        assert re.fullmatch(pattern, expr), f"{rel(path)}: {name} = {expr}: not a number"
        values[path] = _float(expr)
    if not values and not required:
        return None
    return the_one(name, values)


def gains(expr):
    """Kp, Ki, Kd of ``[kp, ki, kd]``, ``PidGains { kp, ki, kd }`` or ``PidGains::new(kp, ki, kd)``."""
    n = rf"\s*({_NUMBER})\s*"
    for form in (rf"\[{n},{n},{n},?\s*\]", rf"(?:\w+::)*\w+::new\({n},{n},{n}\)"):
        m = re.fullmatch(form, expr, re.S)
        if m:
            return tuple(_float(g) for g in m.groups())
    if re.fullmatch(r"(?:\w+::)*\w+\s*\{.*\}", expr, re.S):
        fields = dict(re.findall(rf"\b(kp|ki|kd)\s*:\s*({_NUMBER})", expr))
        if set(fields) == {"kp", "ki", "kd"}:
            return tuple(_float(fields[k]) for k in ("kp", "ki", "kd"))
    return None


def paper_yaml():
    """The paper scenario: the file the Rust code includes as ``PAPER_YAML``."""
    found = {}
    for path, expr in definitions("PAPER_YAML"):
        m = re.fullmatch(r'include_str!\(\s*"([^"]+)"\s*\)', expr)
        if m:
            found[path] = (path.parent / m.group(1)).resolve()
    scenario = the_one("PAPER_YAML", found)
    assert scenario.exists(), scenario
    return yaml.safe_load(scenario.read_text())


# ---- the wire: topics, types, depth, JointState names, node names


def test_topic_names_and_types_are_the_rust_ones():
    specs = {}  # Rust const -> (message type, topic name)
    for path, text in rust_sources().items():
        for m in re.finditer(
            r"\bconst\s+(\w+)\s*:\s*TopicSpec\s*<\s*(\w+)\s*>\s*=\s*TopicSpec::new\(\s*\"([^\"]*)\"", text
        ):
            specs.setdefault(m.group(1), {})[path] = (m.group(2), m.group(3))
    specs = {const: the_one(const, defs) for const, defs in specs.items()}
    ros_types = {}
    for path, text in rust_sources().items():
        for m in re.finditer(r'\bros_message!\(\s*(\w+)\s*,\s*"(\w+)"\s*,\s*"(\w+)"\s*\)', text):
            ros_types.setdefault(m.group(1), {})[path] = f"{m.group(2)}/msg/{m.group(3)}"
    ros_types = {ty: the_one(ty, defs) for ty, defs in ros_types.items()}
    assert "DIAGNOSTICS" in specs and "WAGON_STATE" in specs, specs

    # Every Rust topic constant has a Python one of the same name and value, and its type.
    for const, (rust_type, topic) in specs.items():
        assert getattr(names, const, None) == topic, (const, topic)
        assert names.TOPIC_TYPES[topic] == ros_types[rust_type], (topic, rust_type)
    assert set(names.TOPIC_TYPES) == {topic for _, topic in specs.values()}

    # TOPICS is ALL_TOPICS, in its order.
    all_topics = {}
    for path, expr in definitions("ALL_TOPICS"):
        all_topics[path] = tuple(specs[c][1] for c in re.findall(r"\b(\w+)\.info\(\)", expr))
    assert list(names.TOPICS) == list(the_one("ALL_TOPICS", all_topics))
    assert names.TOPIC_TYPES == {**names.TOPICS, names.DIAGNOSTICS: names.TOPIC_TYPES[names.DIAGNOSTICS]}

    assert names.TOPIC_DEPTH == scalar("TOPIC_DEPTH", "usize")


def test_body_and_wheel_names_are_the_rust_ones():
    assert names.BODY_NAMES == string_array("BODY_NAMES")
    assert names.WHEEL_NAMES == string_array("WHEEL_NAMES")
    # wagon_plant's indices of the coach and the bogie in BODY_NAMES
    assert names.BODY_NAMES[int(scalar("COACH", "usize"))] == names.COACH
    assert names.BODY_NAMES[int(scalar("BOGIE", "usize"))] == names.BOGIE
    assert set(names.ACCELEROMETERS) == {names.COACH, names.BOGIE}


def topic_spec_array(name) -> tuple[str, ...]:
    """The topics of a ``[TopicSpec<T>; N]`` constant, in order."""
    values = {path: tuple(re.findall(r'TopicSpec::new\(\s*"([^"]*)"', expr)) for path, expr in definitions(name)}
    return the_one(name, values)


def test_two_bogie_names_are_the_rust_ones():
    for array in ("CAR_BODY_ACCELEROMETERS", "BOGIE_ACCELEROMETERS", "ACTUATOR_FORCE_COMMANDS", "ACTUATOR_FORCES"):
        assert getattr(names, array) == topic_spec_array(array), array
    for array in ("FLOOR_POINT_NAMES", "CAR_BODY_FRAMES", "BOGIE_FRAMES", "FLEXIBLE_DOF_NAMES"):
        assert getattr(names, array) == string_array(array), array
    assert names.BENDING_DOF_INDEX == scalar("BENDING_DOF_INDEX", "usize")

    # TWO_BOGIE_TOPICS: `NAME.info()` of a topic constant or `ARRAY[i].info()` of an array, in order.
    listed = {}
    for path, expr in definitions("TWO_BOGIE_TOPICS"):
        topics = []
        for const, index in re.findall(r"\b(\w+)(?:\s*\[\s*(\d+)\s*\])?\.info\(\)", expr):
            topics.append(topic_spec_array(const)[int(index)] if index else getattr(names, const))
        listed[path] = tuple(topics)
    assert tuple(names.TWO_BOGIE_TOPICS) == the_one("TWO_BOGIE_TOPICS", listed)
    imu, wrench = names.TOPICS[names.COACH_ACCELEROMETER], names.TOPICS[names.ACTUATOR_FORCE]
    for topic in names.CAR_BODY_ACCELEROMETERS + names.BOGIE_ACCELEROMETERS:
        assert names.TWO_BOGIE_TOPICS[topic] == imu
    for topic in names.ACTUATOR_FORCE_COMMANDS + names.ACTUATOR_FORCES:
        assert names.TWO_BOGIE_TOPICS[topic] == wrench


def test_node_names_are_the_rust_ones():
    modules = {}
    for path, text in rust_sources().items():
        for m in re.finditer(r"\bmod\s+node_names\s*\{(.*?)\}", text, re.S):
            consts = re.findall(r"\bconst\s+(\w+)\s*:\s*&(?:'static\s+)?str\s*=\s*\"([^\"]*)\"", m.group(1))
            modules[path] = tuple(consts)
    rust = the_one("node_names", modules)
    assert rust, "node_names has no constant"
    for const, node in rust:
        assert getattr(names, const, None) == node, (const, node)
    assert names.NODE_NAMES == tuple(node for _, node in rust)


# ---- the paper: gains and scenario


def test_paper_gains_are_the_rust_ones():
    found = {}
    for path, expr in definitions("PAPER_GAINS"):
        if not is_alias(expr):
            g = gains(expr)
            assert g is not None, f"{rel(path)}: PAPER_GAINS = {expr}: cannot read the gains"
            found[path] = g
    assert tuple(names.PAPER_GAINS) == the_one("PAPER_GAINS", found)
    scenario_gains = [
        tuple(run["controller"]["gains"][k] for k in ("kp", "ki", "kd"))
        for run in paper_yaml()["runs"]
        if "gains" in run.get("controller", {})
    ]
    assert scenario_gains and all(g == tuple(names.PAPER_GAINS) for g in scenario_gains), scenario_gains


def test_the_tests_scenario_constants_are_the_paper_scenarios():
    paper = paper_yaml()
    assert PAPER_DURATION_S == paper["duration"]
    assert PERIOD_NS == round(paper["control_period"] * 1e9)
    assert PAPER_STEPS == round(paper["duration"] / paper["control_period"]) + 1
    # short_paper_scenario() names no control period: the scenarios' default
    defaults = {}
    for path, text in rust_sources().items():
        for m in re.finditer(rf"\bfn\s+default_control_period\s*\(\s*\)\s*->\s*f64\s*\{{\s*({_NUMBER})\s*\}}", text):
            defaults[path] = _float(m.group(1))
    assert PERIOD_NS == round(the_one("default_control_period", defaults) * 1e9)
    # wagon_bench's copies of the paper scenario, where they are defined
    for const, want in (("PAPER_DURATION", PAPER_DURATION_S), ("CONTROL_PERIOD", PERIOD_NS / 1e9)):
        value = scalar(const, "f64", required=False)
        assert value is None or value == want, (const, value, want)


# ---- once: no other Python file spells the names or gains again


def python_files():
    for top in (ROOT / "wagon_analysis", ROOT / "tests"):
        for path in sorted(top.rglob("*.py")):
            if not any(part.startswith(".") or part in SKIPPED_DIRS for part in path.relative_to(ROOT).parts):
                yield path


def test_no_other_python_file_spells_a_topic_or_a_gain():
    module = Path(names.__file__).resolve()
    facts = set(names.TOPIC_TYPES) | set(names.TWO_BOGIE_TOPICS) | set(names.PAPER_GAINS)
    found = []
    files = 0
    for path in python_files():
        if path.resolve() == module:
            continue
        files += 1
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Constant) and type(node.value) in (str, float) and node.value in facts:
                found.append(f"{rel(path)}:{node.lineno}: {node.value!r}")
    assert files > 10
    assert not found, "spelt again (take it from wagon_analysis.names):\n" + "\n".join(found)

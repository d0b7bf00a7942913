"""The exported MJCF of a serial base (three or more joints) in MuJoCo: it loads, and its mass
matrix (mj_fullM) and bias forces (qfrc_bias) equal xynr's whole-robot model at random
configurations. The robots: the examples' RRR arm with two rods (scenarios/arm-rrr-wrist-level.toml,
wrist held level) and gantry with a rotating wrist and three rods (scenarios/gantry-ppr.toml), and
RPR, PRR, RRRR and PPR bases with one and three rods; through the Python extension
(`WholeRobot.mjcf`) and, for the examples, the CLI (`xynr export --lang mjcf`, the same text).

The RRR example gives its links' masses (`[robot.base.joint1]` ... `joint3`), and the file
carries them. The gantry and the inline bases give none, so their arm is massless in xynr and
the file carries 1e-12 kg stand-in bodies: they change the matrices by less than 1e-11 of their
scale, inside the 1e-10 the test allows (the two-joint test's bound).

MuJoCo's passive hinge angles are relative to the parent body, xynr's absolute: with y MuJoCo's
qpos and s = the sum of the revolute joints (the last arm body's orientation), x = T y, so
M_mujoco = T' M T and bias_mujoco = T' bias.
"""

import math
import os
import pathlib
import shlex
import subprocess

import numpy as np
import pytest

import xynr

mujoco = pytest.importorskip("mujoco")

ROOT = pathlib.Path(__file__).resolve().parents[2]
# the examples: kind, number of rods, whether the scenario gives the links' masses
EXAMPLES = {"arm-rrr-wrist-level": ("RRR", 2, True), "gantry-ppr": ("PPR", 3, False)}

# joint tables of [robot.base] for the inline cases, each reaching (1, 1) and (2, 1)
BASES = {
    "RPR": 'joints = ["R", "P", "R"], links = [0.0, 0.0, 1.0]',
    "PRR": 'joints = ["P", "R", "R"], links = [0.0, 1.5, 1.0]',
    "RRRR": 'joints = ["R", "R", "R", "R"], links = [1.0, 0.8, 0.6, 0.4]',
    "PPR": 'joints = ["P", "P", "R"], links = [0.0, 0.0, 0.5]',
}


def scenario(letters, n):
    """A rest-to-rest scenario of n one-metre rods on the `letters` base (minimum joint speed)."""
    up = ", ".join(["1.5707963267948966"] * n)
    zeta = ", ".join(["9.81"] + ["0.0"] * (2 * n - 1))
    rods = "\n".join(["[[robot.passive]]\nrod = 1.0\n"] * n)
    return xynr.Scenario.from_toml(
        f"""
name = "mujoco-{letters}-{n}"
[robot]
gravity = 9.81
base = {{ {BASES[letters]} }}
{rods}
[plan]
duration = 10.0
start = {{ x0 = 1.0, y0 = 1.0, theta = [{up}] }}
goal = {{ x0 = 2.0, y0 = 1.0, theta = [{up}] }}
zeta_start = [{zeta}]
zeta_goal = [{zeta}]
"""
    )


def to_absolute(letters, n):
    """T with x = T y: y = MuJoCo's (q, relative hinge angles), x = xynr's (q, absolute theta)."""
    m = len(letters)
    t = np.zeros((m + n, m + n))
    t[:m, :m] = np.eye(m)
    for i in range(n):
        t[m + i, :m] = [1.0 if c == "R" else 0.0 for c in letters]
        t[m + i, m : m + i + 1] = 1.0
    return t


def compare(robot, mjcf, seed):
    """Largest relative difference of MuJoCo's mass matrix and bias forces from xynr's over 20
    random configurations of the `robot` whose MJCF text is `mjcf`."""
    m, n = robot.m, robot.n
    model = mujoco.MjModel.from_xml_string(mjcf)
    data = mujoco.MjData(model)
    assert model.nv == m + n and model.nu == m
    assert np.allclose(model.opt.gravity, [0.0, 0.0, -9.81], rtol=0, atol=0)
    t = to_absolute(robot.kind, n)
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(-2.5, 2.5, m)
        theta = rng.uniform(-math.pi, math.pi, n)
        qd, thd = rng.uniform(-2, 2, m), rng.uniform(-2, 2, n)
        x, xd = np.concatenate([q, theta]), np.concatenate([qd, thd])
        data.qpos[:], data.qvel[:] = np.linalg.solve(t, x), np.linalg.solve(t, xd)
        mujoco.mj_forward(model, data)
        m_mj = np.zeros((m + n, m + n))
        mujoco.mj_fullM(model, data, m_mj)
        m_x = t.T @ robot.mass_matrix(list(q), list(theta)) @ t
        b_x = t.T @ robot.bias(list(q), list(qd), list(theta), list(thd))
        rel_m = np.max(np.abs(m_mj - m_x)) / np.max(np.abs(m_x))
        rel_b = np.max(np.abs(data.qfrc_bias - b_x)) / np.max(np.abs(b_x))
        worst = max(worst, rel_m, rel_b)
        assert rel_m <= 1e-10, (robot.kind, n, m_mj, m_x)
        assert rel_b <= 1e-10, (robot.kind, n, data.qfrc_bias, b_x)
    return worst


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_mjcf_mass_matrix_equals_xynr(name):
    robot = xynr.WholeRobot(xynr.Scenario.from_file(ROOT / "scenarios" / f"{name}.toml"))
    kind, n, masses = EXAMPLES[name]
    assert (robot.kind, robot.n, robot.m, robot.has_arm_masses) == (kind, n, 3, masses)
    mjcf = robot.mjcf()
    assert ("massless in xynr" in mjcf) != masses
    worst = compare(robot, mjcf, 32)
    print(f"{name}: largest relative difference {worst:.1e}")


@pytest.mark.parametrize("letters", list(BASES))
@pytest.mark.parametrize("n", [1, 3])
def test_serial_mjcf_mass_matrix_and_bias_equal_xynr(letters, n):
    robot = xynr.WholeRobot(scenario(letters, n))
    worst = compare(robot, robot.mjcf(), 40 + n)
    print(f"{letters} n={n}: largest relative difference {worst:.1e}")


def test_serial_urdf_has_every_joint_and_link():
    robot = xynr.WholeRobot(scenario("RPR", 2))
    urdf = robot.urdf()
    assert urdf.startswith('<?xml version="1.0"?>')
    # no joint ranges given: the revolute joints are continuous
    for name, kind in [("q1", "continuous"), ("q2", "prismatic"), ("q3", "continuous"), ("theta2", "continuous")]:
        assert f'<joint name="{name}" type="{kind}">' in urdf, name
    assert urdf.count("<inertial>") == 5


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_cli_export_of_the_examples_is_the_extensions_mjcf(tmp_path, root, name):
    """`xynr export --lang mjcf` writes the same MJCF as WholeRobot.mjcf, and MuJoCo loads it (the
    CLI is $XYNR_CLI, else cargo run as conftest.py says)."""
    cli = shlex.split(os.environ.get("XYNR_CLI", "cargo run --quiet --release -p runtime --"))
    path = root / "scenarios" / f"{name}.toml"
    subprocess.run(
        cli + ["export", str(path), "--lang", "mjcf", "--out", str(tmp_path)],
        cwd=root,
        check=True,
        stdout=subprocess.DEVNULL,
    )
    text = (tmp_path / f"{name}.xml").read_text()
    robot = xynr.WholeRobot(xynr.Scenario.from_file(path))
    assert text == robot.mjcf()
    model = mujoco.MjModel.from_xml_string(text)
    assert model.nv == robot.m + robot.n

"""The exported MJCF in MuJoCo: its mass matrix (mj_fullM) and bias forces (qfrc_bias) equal
xynr's whole-robot model at random states, for the four base kinds and n = 1..4.

MuJoCo's passive hinge angles are relative to the parent body (the MJCF's convention), xynr's
are absolute: x = (q1, q2, theta) = T y with y MuJoCo's qpos, so M_mujoco = T' M T and
bias_mujoco = T' bias.
"""

import math

import numpy as np
import pytest

import xynr

mujoco = pytest.importorskip("mujoco")

# (kind, base table) with real link masses: two R links, R then P, P then R, two P joints
BASES = {
    "RR": 'kind = "RR", links = [3.5, 2.5], joint1 = { mass = 20.0, com = 1.75, inertia = 20.4 }, '
    "joint2 = { mass = 10.0, com = 1.1, inertia = 5.2 }",
    "RP": 'kind = "RP", joint1 = { mass = 15.0, com = 1.2, inertia = 7.0 }, joint2 = { mass = 4.0 }',
    "PR": 'kind = "PR", links = [1.5], joint1 = { mass = 12.0 }, joint2 = { mass = 3.0, com = 0.7, inertia = 0.6 }',
    "PP": 'kind = "PP", joint1 = { mass = 9.0 }, joint2 = { mass = 5.0 }',
}


def scenario(kind, n, gravity=9.81):
    """A feasible rest-to-rest scenario of n one-metre rods on the `kind` base with arm masses."""
    up = ", ".join(["1.5707963267948966"] * n)
    zeta = ", ".join(["9.81"] + ["0.0"] * (2 * n - 1))
    rods = "\n".join(["[[robot.passive]]\nrod = 1.0\n"] * n)
    return xynr.Scenario.from_toml(
        f"""
name = "mujoco-{kind}-{n}"
[robot]
gravity = {gravity}
base = {{ {BASES[kind]} }}
{rods}
[plan]
duration = 10.0
start = {{ x0 = 1.0, y0 = 1.0, theta = [{up}] }}
goal = {{ x0 = 2.0, y0 = 1.0, theta = [{up}] }}
zeta_start = [{zeta}]
zeta_goal = [{zeta}]
"""
    )


def frame_angle(kind, q):
    """Orientation of the body the chain hangs from (the offset of MuJoCo's first passive angle)."""
    return {"RR": q[0] + q[1], "RP": q[0], "PR": q[1], "PP": 0.0}[kind]


def to_absolute(kind, n):
    """T with x = T y: y = MuJoCo's (q1, q2, relative hinge angles), x = xynr's coordinates."""
    t = np.zeros((n + 2, n + 2))
    t[0, 0] = t[1, 1] = 1.0
    s = {"RR": [1.0, 1.0], "RP": [1.0, 0.0], "PR": [0.0, 1.0], "PP": [0.0, 0.0]}[kind]
    for i in range(n):
        t[2 + i, 0:2] = s
        t[2 + i, 2 : 3 + i] = 1.0
    return t


@pytest.mark.parametrize("kind", list(BASES))
@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_mass_matrix_and_bias_equal_xynr(kind, n):
    robot = xynr.WholeRobot(scenario(kind, n))
    model = mujoco.MjModel.from_xml_string(robot.mjcf())
    data = mujoco.MjData(model)
    assert model.nv == n + 2 and model.nu == 2
    assert np.allclose(model.opt.gravity, [0.0, 0.0, -9.81], rtol=0, atol=0)
    t = to_absolute(kind, n)
    rng = np.random.default_rng(30 + n)
    worst = 0.0
    for _ in range(20):
        q = np.array([rng.uniform(-3, 3), rng.uniform(0.3, 2.8) if kind[1] == "R" else rng.uniform(0.3, 3.0)])
        theta = rng.uniform(-math.pi, math.pi, n)
        qd = rng.uniform(-2, 2, 2)
        thd = rng.uniform(-2, 2, n)
        x, xd = np.concatenate([q, theta]), np.concatenate([qd, thd])
        y, yd = np.linalg.solve(t, x), np.linalg.solve(t, xd)
        data.qpos[:], data.qvel[:] = y, yd
        mujoco.mj_forward(model, data)
        m_mj = np.zeros((n + 2, n + 2))
        mujoco.mj_fullM(model, data, m_mj)
        m_x = t.T @ robot.mass_matrix(q, theta) @ t
        b_x = t.T @ robot.bias(q, qd, theta, thd)
        rel_m = np.max(np.abs(m_mj - m_x)) / np.max(np.abs(m_x))
        rel_b = np.max(np.abs(data.qfrc_bias - b_x)) / np.max(np.abs(b_x))
        worst = max(worst, rel_m, rel_b)
        assert rel_m <= 1e-10, (kind, n, m_mj, m_x)
        assert rel_b <= 1e-10, (kind, n, data.qfrc_bias, b_x)
    print(f"{kind} n={n}: largest relative difference {worst:.1e}")


def test_urdf_has_every_joint_and_link():
    robot = xynr.WholeRobot(scenario("RR", 3))
    urdf = robot.urdf()
    for name in ["q1", "q2", "theta1", "theta2", "theta3"]:
        assert f'<joint name="{name}"' in urdf
    assert urdf.count("<inertial>") == 5


def test_export_needs_arm_masses(root):
    sc = xynr.Scenario.from_file(root / "scenarios" / "paper-tracking-gravity.toml")
    robot = xynr.WholeRobot(sc)
    assert not robot.has_arm_masses
    with pytest.raises(xynr.InputError, match="robot.base.joint1.mass"):
        robot.mjcf()

"""xynr.Tracker closing the loop on MuJoCo (python/examples/mujoco_tracking.py): the paper's gravity
tracking case from its off-path start, on RR and PR arms with real link masses, n = 2 and 3, at a
1 ms period over the plan's whole 10 s. The CP_n error converges, and its peak, its value halfway
and its final value are within a factor 1.5 of xynr's own sampled run of the same scenario at the
same period that holds what MuJoCo holds: the tracker's joint torques, over each period, on the
whole robot (arm and chain; `Tracker.sampled_run(hold="torque")`).

Measured (docs/real-arm.md): MuJoCo's final error over the torque-held run's is 1.00000 (RR,
n = 2), 1.00005 (RR, n = 3), and the peaks and halfway values agree to 1e-5. Against the
acceleration-held run (the command a held on the chain alone) the RR final ratios are 1.68 and
0.41: the difference between holding a torque and holding an acceleration, not the model.
"""

import importlib.util

import numpy as np
import pytest

import xynr

mujoco = pytest.importorskip("mujoco")

# uniform beams (centre of mass mid-length, inertia m L^2 / 12) on the RR arm; a 12 kg carriage
# and a 2 m link of 6 kg on the PR slide (its reach 2 m keeps |y0| = 1 m clear of the singular
# vertical link)
BASES = {
    "RR": 'kind = "RR", links = [3.5, 2.5], elbow = "right", '
    "joint1 = { mass = 20.0, com = 1.75, inertia = 20.416666666666668 }, "
    "joint2 = { mass = 10.0, com = 1.25, inertia = 5.208333333333333 }",
    "PR": 'kind = "PR", links = [2.0], elbow = "right", joint1 = { mass = 12.0 }, '
    "joint2 = { mass = 6.0, com = 1.0, inertia = 2.0 }",
}
UP = "1.5707963267948966"


def gravity_case(kind, n):
    """The paper's gravity tracking case (scenarios/paper-tracking-gravity.toml) with n rods on
    the `kind` arm: rest to rest from (1, 1) to (2, 1) in 10 s, tracked from 10 cm off the path."""
    theta = ", ".join([UP] * n)
    zeta = ", ".join(["9.81"] + ["0.0"] * (2 * n - 1))
    rods = "\n".join(["[[robot.passive]]\nrod = 1.0\n"] * n)
    return xynr.Scenario.from_toml(
        f"""
name = "mujoco-tracking-{kind}-{n}"
[robot]
gravity = 9.81
base = {{ {BASES[kind]} }}
{rods}
[plan]
duration = 10.0
start = {{ x0 = 1.0, y0 = 1.0, theta = [{theta}] }}
goal = {{ x0 = 2.0, y0 = 1.0, theta = [{theta}] }}
zeta_start = [{zeta}]
zeta_goal = [{zeta}]
[track]
start = {{ x0 = 0.9, y0 = 1.0, theta = [{theta}] }}
poles = [-2.0]
"""
    )


@pytest.fixture(scope="module")
def example(root):
    spec = importlib.util.spec_from_file_location("mujoco_tracking", root / "python" / "examples" / "mujoco_tracking.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("kind", ["RR", "PR"])
@pytest.mark.parametrize("n", [2, 3])
def test_mujoco_closed_loop_matches_xynrs_sampled_run(example, kind, n):
    r = example.compare(gravity_case(kind, n), period=0.001, hold="torque")
    assert r["faults"] == 0
    e = r["mujoco"]
    assert np.all(np.isfinite(e))
    # converges: from the 10 cm start to a small fraction of it, and still falling over the last
    # quarter of the run (its peak there below that of the second quarter)
    quarter = len(e) // 4
    assert e[-1] < 0.01 * e[0], (e[0], e[-1])
    assert e[3 * quarter :].max() < e[quarter : 2 * quarter].max()
    (m_max, x_max), (m_final, x_final) = r["max"], r["final"]
    half, x_half = e[len(e) // 2], r["xynr"][len(e) // 2]
    print(
        f"{kind} n={n}: max {m_max:.3e} (xynr {x_max:.3e}), at T/2 {half:.3e} (xynr {x_half:.3e}), "
        f"final {m_final:.3e} (xynr {x_final:.3e})"
    )
    assert len(r["xynr"]) == len(e)
    assert 1 / 1.5 <= m_max / x_max <= 1.5
    assert 1 / 1.5 <= half / x_half <= 1.5
    assert 1 / 1.5 <= m_final / x_final <= 1.5


def test_sampled_run_names_a_bad_hold():
    tracker = xynr.Tracker(gravity_case("RR", 2))
    with pytest.raises(xynr.InputError, match='hold: must be "acceleration" or "torque"'):
        tracker.sampled_run(hold="force")


def test_tracker_refuses_a_massless_arm_and_bad_input(root):
    sc = xynr.Scenario.from_file(root / "scenarios" / "paper-tracking-gravity.toml")
    with pytest.raises(xynr.InputError, match="robot.base.joint1.mass"):
        xynr.Tracker(sc)
    arm = gravity_case("RR", 2)
    with pytest.raises(xynr.InputError, match="period"):
        xynr.Tracker(arm, period=0.0)
    tracker = xynr.Tracker(arm)
    with pytest.raises(xynr.InputError, match="expected 4 values"):
        tracker.step(0.0, [0.0] * 3, [0.0] * 4)
    # a non-finite measurement is a fault: the last good torques (none yet: zeros) again
    assert tracker.step(0.0, [float("nan")] * 4, [0.0] * 4) == [0.0, 0.0]
    assert tracker.faults == 1 and "not finite" in tracker.last_fault

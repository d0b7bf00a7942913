"""Each exception class, raised with the Rust message that names the field and the fix."""

import numpy as np
import pytest

import xynr

CLASSES = [
    xynr.InputError,
    xynr.SingularityError,
    xynr.LimitError,
    xynr.SimulationError,
    xynr.NumericalError,
    xynr.FileError,
    xynr.InternalError,
]


def test_hierarchy():
    for c in CLASSES:
        assert issubclass(c, xynr.XynrError) and c is not xynr.XynrError
    assert issubclass(xynr.XynrError, Exception)


def test_input_error_robot_field():
    with pytest.raises(xynr.InputError, match=r"robot.passive\[0\].mass"):
        xynr.Robot([{"mass": -1.0, "com": 0.5, "inertia": 0.1}])
    with pytest.raises(xynr.InputError, match=r"links\[1\].colour: unknown key"):
        xynr.Robot([{"rod": 1.0}, {"rod": 1.0, "colour": 3}])
    with pytest.raises(xynr.InputError, match=r"centre-of-percussion hinge fails.*use inertia ="):
        xynr.Robot([{"mass": 1.0, "com": 0.5, "inertia": 0.1, "length": 0.9}])


def test_a_too_short_link_is_refused_as_the_scenario_file_refuses_it(root):
    text = (root / "scenarios" / "paper-tracking-gravity.toml").read_text()
    assert text.count("rod = 1.0") == 2
    with pytest.raises(xynr.InputError) as from_file:
        xynr.Scenario.from_toml(text.replace("rod = 1.0", "rod = 1e-9", 1))
    with pytest.raises(xynr.InputError) as from_python:
        xynr.Robot([{"rod": 1e-9}, {"rod": 1.0}])
    assert str(from_python.value) == str(from_file.value)
    assert str(from_python.value).startswith("robot.passive[0].rod: 1e-9 m is shorter than 1e-6 m")


def test_input_error_array_shape_and_nan():
    r = xynr.Robot.paper()
    with pytest.raises(xynr.InputError, match=r"jet: expected an array of shape \(\.\.\., 2, 7\)"):
        r.flat_map(np.zeros((2, 6)))
    with pytest.raises(xynr.InputError, match=r"state: expected an array of shape \(\.\.\., 12\)"):
        r.state_to_flat(np.zeros(11))
    with pytest.raises(xynr.InputError, match="not finite"):
        r.state_to_flat(np.full(12, np.nan))
    with pytest.raises(xynr.InputError, match="impl"):
        xynr.Robot.paper(impl="fast")


def test_input_error_scenario(root):
    text = (root / "scenarios" / "paper-tracking-gravity.toml").read_text()
    with pytest.raises(xynr.InputError, match="unknown field `colour`"):
        xynr.Scenario.from_toml(text.replace("[robot]", "[robot]\ncolour = 1", 1), name="x.toml")
    sc = xynr.Scenario.from_toml(text)
    with pytest.raises(xynr.InputError, match="plan.duration"):
        sc.replace(duration=-1.0)
    with pytest.raises(xynr.InputError, match="ambiguous"):
        sc.replace(x0=0.1)
    with pytest.raises(xynr.InputError, match="no such field"):
        sc.replace(colour=1)


def test_singularity_error():
    # a CP at rest without gravity: zeta_n^(0) = 0, the link angle is undefined
    with pytest.raises(xynr.SingularityError, match="dynamic singularity"):
        xynr.Robot.paper(gravity=0.0).flat_map(np.zeros((2, 7)))


def test_limit_error(root):
    sc = xynr.Scenario.from_file(root / "scenarios" / "limits-shortest.toml")
    too_short = sc.replace({"plan.duration": 0.5 * sc.check().duration, "plan.max_duration": None})
    with pytest.raises(xynr.LimitError, match="plan.limits"):
        too_short.plan()
    check = too_short.check()
    assert not check.feasible and "plan.limits" in check.reason


def test_optimiser_infeasible_is_a_limit_error(root):
    # at rest with the links up the base accelerates at g0 = 9.81 whatever the free
    # coefficients are, so the optimiser cannot meet accel = 9
    sc = xynr.Scenario.from_file(root / "scenarios" / "gravity-optimised.toml")
    with pytest.raises(xynr.LimitError, match="plan.limits.accel: no plan of the optimiser's family"):
        sc.replace({"plan.limits.accel": 9.0}).plan()


def test_simulation_error(root):
    # the near-singular n = 3 plan under RK4 at 1 ms fails its self-check (README)
    sc = xynr.Scenario.from_file(root / "scenarios" / "n3-low-zeta.toml").replace({"sim.method": "rk4"})
    run = sc.run()
    assert run.status == "inaccurate"
    with pytest.raises(xynr.SimulationError, match="error-dynamics residual .* exceeds"):
        run.raise_for_status()


def test_a_base_that_leaves_its_workspace_stops_the_run(root):
    # the RR arm on a shoulder that barely reaches its plan, started with the links swung away:
    # the tracker pulls the base out of its annulus within 0.05 s
    lines = (root / "scenarios" / "arm-rr-gravity.toml").read_text().splitlines()
    lines = [l for l in lines if not l.startswith("joint")]
    text = "\n".join(lines).replace("links = [3.5, 2.5]", "links = [1.24, 1.0]")
    text = text.replace("start = { x0 = 0.9, y0 = 1.0, theta = [1.5707963267948966, 1.5707963267948966] }",
                        "start = { x0 = 1.5, y0 = 1.6, theta = [1.0, 2.0] }")
    run = xynr.Scenario.from_toml(text).run()
    assert run.status == "stopped"
    t, why = run.stopped
    assert why.startswith(f"robot.base: the base point leaves the workspace at t = {t}: base point (")
    assert len(run["t"]) == len(run) and run["t"][-1] < t
    with pytest.raises(xynr.SimulationError, match="leaves the workspace"):
        run.raise_for_status()


def test_numerical_error():
    r = xynr.Robot.paper(gravity=9.81)
    jet = np.zeros((2, 7))
    jet[1, 2] = 1e300  # an acceleration no arm has: its square overflows
    with pytest.raises((xynr.NumericalError, xynr.SingularityError)) as e:
        r.flat_map(jet)
    assert isinstance(e.value, xynr.XynrError)


def test_file_error(tmp_path):
    with pytest.raises(xynr.FileError, match="cannot read"):
        xynr.Scenario.from_file(tmp_path / "missing.toml")

"""The joint torques from Python: plan.sample()["tau"] is the CSV's nominal torque, and
WholeRobot.torques is the CSV's actual torque at the row's state (docs/real-arm.md)."""

import numpy as np

import xynr


def test_sampled_tau_is_the_runs_nominal_tau(root):
    sc = xynr.Scenario.from_file(root / "scenarios" / "arm-rr-gravity.toml").replace({"sim.dt": 0.01})
    run = sc.run()
    assert run.status == "ok", run.hint
    s = sc.plan().sample(run["t"])
    assert s["tau"].shape == (len(run), 2)
    np.testing.assert_allclose(s["tau"][:, 0], run["tau1_ref"], rtol=1e-12, atol=0)
    np.testing.assert_allclose(s["tau"][:, 1], run["tau2_ref"], rtol=1e-12, atol=0)
    # the arm's own weight: far above the chain's 2 kg hanging from the base point
    assert np.min(np.abs(run["tau1"])) > 100.0


def test_whole_robot_torques_are_the_csv_torques(root):
    sc = xynr.Scenario.from_file(root / "scenarios" / "arm-rr-gravity.toml").replace({"sim.dt": 0.01})
    run = sc.run()
    w = xynr.WholeRobot(sc)
    assert w.has_arm_masses and w.n == 2
    a1, a2 = 3.5, 2.5
    for i in range(0, len(run), 97):
        q = np.array([run["q1"][i], run["q2"][i]])
        # joint rates from the base velocity: J q' = (dx0, dy0)
        j = np.array(
            [
                [-a1 * np.sin(q[0]) - a2 * np.sin(q.sum()), -a2 * np.sin(q.sum())],
                [a1 * np.cos(q[0]) + a2 * np.cos(q.sum()), a2 * np.cos(q.sum())],
            ]
        )
        qd = np.linalg.solve(j, [run["dx0"][i], run["dy0"][i]])
        th = [run["th1"][i], run["th2"][i]]
        thd = [run["dth1"][i], run["dth2"][i]]
        tau = w.torques(q, qd, th, thd, [run["ax"][i], run["ay"][i]])
        np.testing.assert_allclose(tau, [run["tau1"][i], run["tau2"][i]], rtol=1e-9, atol=0)

"""xynr's on-board tracker closing the loop on MuJoCo: the whole robot (arm with its link masses,
passive chain, gravity) exported as MJCF, and every period MuJoCo's joint state read, the tracker
stepped, its joint torques written to MuJoCo's motors. Prints the CP_n tracking error beside
xynr's own sampled runs of the same scenario at the same period, and draws them: the torque-held
run (the tracker's torques held over each period on xynr's whole robot, arm and chain: what
MuJoCo's motors do) and the acceleration-held run (the command a held on the chain alone).

    python python/examples/mujoco_tracking.py [--scenario FILE] [--period 0.001]
        [--hinge-offset 0.0] [--out mujoco-tracking.png]

MuJoCo's passive hinge angles are relative to the parent body, the tracker's absolute: x = T y,
with y MuJoCo's qpos (docs/real-arm.md). MuJoCo steps once per period (RK4), the torques held.
"""

import argparse
import pathlib
import sys

import numpy as np

import xynr

ROOT = pathlib.Path(__file__).resolve().parents[2]

# which base joints turn the body the chain hangs from: its angle is s . (q1, q2)
FRAME = {"RR": (1.0, 1.0), "RP": (1.0, 0.0), "PR": (0.0, 1.0), "PP": (0.0, 0.0)}


def to_absolute(kind, n):
    """T with x = T y: y = MuJoCo's (q1, q2, relative hinge angles), x = the tracker's joints."""
    t = np.zeros((n + 2, n + 2))
    t[0, 0] = t[1, 1] = 1.0
    for i in range(n):
        t[2 + i, 0:2] = FRAME[kind]
        t[2 + i, 2 : 3 + i] = 1.0
    return t


def closed_loop(scenario, period=0.001, hinge_offset=0.0):
    """Runs the scenario's [track] case on MuJoCo over the plan's duration; every passive hinge
    moved `hinge_offset` m along its link (the tracker keeps the ideal robot). Returns the sample
    times, |CP_ref - CP| at each (CP_n from MuJoCo's joints by the tracker's model, as xynr's own
    runs measure it) and the tracker's fault count."""
    import mujoco

    robot = xynr.WholeRobot(scenario)
    model = mujoco.MjModel.from_xml_string(robot.mjcf(hinge_offset))
    model.opt.timestep = period  # one MuJoCo step per control period
    data = mujoco.MjData(model)
    tracker = xynr.Tracker(scenario, period)
    n = tracker.n
    t_mat = to_absolute(robot.kind, n)
    x0, xd0 = tracker.start()
    data.qpos[:] = np.linalg.solve(t_mat, x0)
    data.qvel[:] = np.linalg.solve(t_mat, xd0)
    steps = round(tracker.duration / period)
    times, errors = np.empty(steps + 1), np.empty(steps + 1)
    for k in range(steps + 1):
        t = k * period
        tau = tracker.step(t, t_mat @ data.qpos, t_mat @ data.qvel)
        times[k] = t
        errors[k] = np.hypot(*tracker.cp_error)
        data.ctrl[:] = tau
        mujoco.mj_step(model, data)
    return times, errors, tracker.faults


def compare(scenario, period=0.001, hinge_offset=0.0, hold="torque"):
    """MuJoCo's closed loop and xynr's own sampled run of the same scenario and hinges, holding
    `hold` ("torque", as MuJoCo's motors do, or "acceleration") over each period: a dict of both
    error curves, their peaks and final values (MuJoCo's, xynr's), and the tracker's fault count."""
    t, e, faults = closed_loop(scenario, period, hinge_offset)
    own = xynr.Tracker(scenario, period).sampled_run(hinge_offset, hold=hold)
    return {
        "t": t,
        "mujoco": e,
        "xynr_t": own["t"],
        "xynr": own["cp_error"],
        "faults": faults,
        "max": (float(e.max()), float(own["cp_error"].max())),
        "final": (float(e[-1]), float(own["cp_error"][-1])),
    }


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(ROOT / "scenarios" / "arm-rr-gravity.toml"))
    p.add_argument("--period", type=float, default=0.001)
    p.add_argument("--hinge-offset", type=float, default=0.0)
    p.add_argument("--out", default="mujoco-tracking.png")
    args = p.parse_args(argv)

    sc = xynr.Scenario.from_file(args.scenario)
    r = compare(sc, args.period, args.hinge_offset)
    if r["faults"]:
        print(f"the tracker faulted {r['faults']} times", file=sys.stderr)
        return 1
    accel = xynr.Tracker(sc, args.period).sampled_run(args.hinge_offset, hold="acceleration")
    a_err = accel["cp_error"]
    print(
        f"{sc.name}, period {args.period} s, hinge offset {args.hinge_offset} m: CP_n error "
        f"MuJoCo max {r['max'][0]:.3e} m, final {r['final'][0]:.3e} m; "
        f"xynr torque-held max {r['max'][1]:.3e} m, final {r['final'][1]:.3e} m; "
        f"xynr acceleration-held max {a_err.max():.3e} m, final {a_err[-1]:.3e} m"
    )

    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt

    tiny = np.finfo(float).tiny
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.semilogy(r["t"], r["mujoco"] + tiny, label="MuJoCo, xynr.Tracker torques", lw=1.5)
    ax.semilogy(r["xynr_t"], r["xynr"] + tiny, "--", label="xynr's torque-held sampled run", lw=1.2)
    ax.semilogy(accel["t"], a_err + tiny, ":", label="xynr's acceleration-held sampled run", lw=1.2)
    ax.set_xlabel("t (s)")
    ax.set_ylabel("CP_n tracking error (m)")
    ax.set_title(f"{sc.name}: period {args.period * 1e3:g} ms, hinge offset {args.hinge_offset * 1e3:g} mm")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

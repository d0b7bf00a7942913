"""Off-CP hinges on MuJoCo: the closed loop of mujoco_tracking.py on the same robot with its passive
hinge moved 1, 3 and 10 mm along the link from the centre of percussion (the tracker keeps the
ideal robot), beside xynr's own sampled run with the same hinge and beside what `xynr robust`'s
hinge criterion (the continuous controller) predicts for that offset. Prints a Markdown table.

    python python/examples/off_cp_hinges.py [--scenario FILE] [--period 0.001]

The scenario needs n = 2, whose one moved hinge is what `xynr robust` moves (it moves one hinge at
a time, the export every hinge). From the [track] start the peak is the start's own error; a
second table starts on the path, where every error is the hinge's (and the hold's).
"""

import argparse
import pathlib
import sys

import numpy as np

import xynr

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from mujoco_tracking import ROOT, compare  # noqa: E402

OFFSETS = [0.0, 0.001, 0.003, 0.010]


def robust_hinge(text, name, fraction):
    """`xynr robust --quick`'s hinge-2 trial at +fraction of the joint spacing: (final, max)."""
    table = f"\n[robust]\nhinge = [{-fraction!r}, {fraction!r}]\nquick_points = 3\n"
    trials = xynr.Scenario.from_toml(text + table, name).robust(quick=True).trials
    pick = (trials["parameter"] == "hinge2") & np.isclose(trials["value"], fraction, rtol=1e-12, atol=0)
    (i,) = np.flatnonzero(pick)
    return float(trials["final_error"][i]), float(trials["max_error"][i])


def table(sc, period, spacing):
    """One Markdown table of `sc`'s closed loops, a row per offset; None when the tracker faulted."""
    text = sc.to_toml()
    print(
        "| hinge offset | MuJoCo final | MuJoCo peak | xynr sampled final | xynr sampled peak | "
        f"xynr robust final | xynr robust peak |"
    )
    print("|---|---|---|---|---|---|---|")
    for d in OFFSETS:
        # the acceleration hold, as `xynr robust`'s sampling criterion runs it
        r = compare(sc, period, d, hold="acceleration")
        if r["faults"]:
            print(f"the tracker faulted {r['faults']} times at offset {d}", file=sys.stderr)
            return None
        rob = f"{{:.3e}} m | {{:.3e}} m".format(*robust_hinge(text, sc.name, d / spacing)) if d > 0 else "- | -"
        print(
            f"| {d * 1e3:g} mm | {r['final'][0]:.3e} m | {r['max'][0]:.3e} m | {r['final'][1]:.3e} m | "
            f"{r['max'][1]:.3e} m | {rob} |"
        )
    return True


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default=str(ROOT / "scenarios" / "arm-rr-gravity.toml"))
    p.add_argument("--period", type=float, default=0.001)
    args = p.parse_args(argv)
    sc = xynr.Scenario.from_file(args.scenario)
    if sc.n != 2:
        print("the table needs n = 2 (xynr robust moves one hinge at a time)", file=sys.stderr)
        return 2
    spacing = float(sc.robot.l[0])
    print(f"{sc.name}, period {args.period} s; xynr robust's hinge2 = offset / {spacing:.6g} m")
    print("\nFrom the [track] start (off the path):\n")
    if table(sc, args.period, spacing) is None:
        return 1
    print("\nFrom the plan's start (on the path: every error is the hinge's, and the hold's):\n")
    if table(sc.replace({"track.start": None}), args.period, spacing) is None:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""xynr.sweep: the grid run on a dask.distributed cluster (two worker processes) gives the table
`xynr sweep` writes for the same points, byte for byte; scenarios and tables pickle."""

import os
import pickle
import shlex
import subprocess

import numpy as np
from dask.distributed import Client, LocalCluster

import xynr
from conftest import ROOT

# two durations x two rods, one refused by the scenario's validation: a failed row among them
VARY = {"plan.duration": "[5.0, 6.0]", "robot.passive[1].rod": "[-1.0, 0.9]"}


def short_scenario(tmp_path):
    text = (ROOT / "scenarios" / "paper-tracking-no-gravity.toml").read_text()
    f = tmp_path / "s.toml"
    f.write_text(text.replace("dt = 0.001", "dt = 0.01").replace("duration = 10.0", "duration = 6.0"))
    return f


def cli_table(tmp_path, f):
    cli = shlex.split(os.environ.get("XYNR_CLI", "cargo run --quiet --release -p runtime --"))
    vary = [a for k, v in VARY.items() for a in ("--vary", f"{k}={v}")]
    out = tmp_path / "cli"
    subprocess.run(cli + ["sweep", str(f)] + vary + ["--out", str(out)], cwd=ROOT, check=True, capture_output=True)
    return (out / "paper-tracking-no-gravity-sweep.csv").read_text()


def test_a_dask_sweep_is_the_cli_table(tmp_path):
    f = short_scenario(tmp_path)
    expected = cli_table(tmp_path, f)
    sc = xynr.Scenario.from_file(str(f))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        with Client(cluster) as client:
            table = xynr.sweep(sc, VARY, executor=client.get_executor())
            # the points ran in the workers, which are other processes
            pids = client.run(os.getpid)
            assert len(pids) == 2 and os.getpid() not in pids.values()
    assert xynr.sweep_csv(table) == expected
    assert list(table["status"]) == ["failed", "ok", "failed", "ok"]
    assert np.isnan(table["max_error"][0]) and table["max_error"][1] > 0.01
    assert "robot.passive[1].rod" in str(table["error"][0])
    # in this process, without an executor: the same table
    assert xynr.sweep_csv(xynr.sweep(sc, VARY)) == expected


def test_scenarios_and_tables_pickle(tmp_path):
    sc = xynr.Scenario.from_file(str(short_scenario(tmp_path)))
    back = pickle.loads(pickle.dumps(sc))
    assert back.to_toml() == sc.to_toml() and back.name == sc.name
    table = xynr.sweep(sc, {"plan.duration": [6.0]})
    assert xynr.sweep_csv(pickle.loads(pickle.dumps(table))) == xynr.sweep_csv(table)


def test_bad_vary_is_refused_by_name(tmp_path):
    sc = xynr.Scenario.from_file(str(short_scenario(tmp_path)))
    for vary, words in [
        ({"plan.nope": "1:2:2"}, "not a field"),
        ({"plan.duration": "[]"}, "no values"),
        ({"plan.duration": 5.0}, "SPEC string"),
        ({"plan.duration": "5:6:20"}, "more than the 10 allowed"),
    ]:
        try:
            xynr.sweep(sc, vary, max_points=10)
        except xynr.XynrError as e:
            assert words in str(e), (vary, str(e))
        else:
            raise AssertionError(f"{vary} was accepted")


def test_a_bad_grid_is_an_input_error_naming_the_argument(tmp_path):
    # the library names its arguments (the CLI spells them as --vary and --max-points)
    sc = xynr.Scenario.from_file(str(short_scenario(tmp_path)))
    for vary, start in [
        ({"plan.duration": "5:6:20"}, "max_points: the grid has 20 points, more than the 10 allowed"),
        ({"plan.nope": "1:2:2"}, "plan.nope=1:2:2: plan.nope is not a field"),
    ]:
        try:
            xynr.sweep(sc, vary, max_points=10)
        except xynr.InputError as e:
            assert str(e).startswith(start), (vary, str(e))
        else:
            raise AssertionError(f"{vary} was accepted")


def test_replace_takes_the_sweeps_paths(tmp_path):
    # Scenario.replace and --vary share one path syntax, indices included
    sc = xynr.Scenario.from_file(str(short_scenario(tmp_path)))
    assert "rod = 1.25" in sc.replace({"robot.passive[1].rod": 1.25}).to_toml()
    try:
        sc.replace({"robot.passive[7].rod": 1.0})
    except xynr.InputError as e:
        assert "robot.passive has 2 elements, so there is no [7]" in str(e)
    else:
        raise AssertionError("an index past the links was accepted")

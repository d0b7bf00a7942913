"""``xynr.sweep``: a grid of scenario variants run on any ``concurrent.futures`` executor.

The grid, each point's run and the table's format are the Rust ones of ``xynr sweep`` (the
extension's ``sweep_points``, ``sweep_run`` and ``sweep_csv``); this module only hands the
points to the executor and builds the columns. A point travels to a worker as its scenario's
TOML text and comes back as plain values, so any executor works: a thread pool, a process
pool, or a ``dask.distributed.Client``'s ``get_executor()``.
"""

import numpy as np

from . import _xynr

#: The numeric outputs of each point, in the table's order (the extension's, so the CLI's).
OUTPUTS = tuple(_xynr.SWEEP_OUTPUTS)


def _run_point(job):
    """One point on a worker: ``job`` is (file, TOML text, robust, quick, seed)."""
    file, text, robust, quick, seed = job
    return _xynr.sweep_run(file, text, robust, quick, seed)


class SweepTable(dict):
    """The table of a sweep as a dict of numpy columns, with the sweep's ``title`` and ``header``
    (the CSV's first two lines) so that :func:`sweep_csv` can write it as ``xynr sweep`` does."""

    def __init__(self, columns, title, header, fields):
        super().__init__(columns)
        self.title = title
        self.header = header
        self.fields = list(fields)

    def __reduce__(self):
        return (SweepTable, (dict(self), self.title, self.header, self.fields))


def _column(values):
    """A numpy column: int64 or float64 when every value is one, else an object array."""
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    if all(isinstance(v, float) for v in values):
        return np.array(values, dtype=np.float64)
    col = np.empty(len(values), dtype=object)
    col[:] = values
    return col


def sweep(scenario, vary, executor=None, *, robust=False, quick=True, seed=1, max_points=10000):
    """Runs the grid of ``scenario`` over ``vary`` and returns its table, one row per point.

    ``vary`` maps a field's dotted path (as ``Scenario.replace`` takes it: ``"plan.duration"``,
    ``"robot.passive[1].rod"``) to a SPEC string as ``xynr sweep --vary`` takes it
    (``"6:10:5"``, ``"[1.0, 2.0]"``, ``"random(0.5, 1.5, 20, 7)"``) or to a list or array of
    values; several fields make a grid, the first slowest. ``robust`` adds the robustness score
    (``quick`` its short sweep, ``seed`` its seed). ``executor`` is any
    ``concurrent.futures.Executor`` (``Client.get_executor()`` for Dask); None runs the points
    here, one after the other. A point that fails to plan or run is a row with its error.

    Returns a pandas DataFrame when pandas is installed (``attrs`` holds the title and header),
    else a :class:`SweepTable` (a dict of numpy columns). :func:`sweep_csv` writes either as
    ``xynr sweep`` writes ``NAME-sweep.csv``, so ``xynr merge`` and other tools read it alike.
    """
    file, title, header, fields, points = _xynr.sweep_points(
        scenario, dict(vary), robust=robust, quick=quick, seed=seed, max_points=max_points
    )
    jobs = [(file, text, robust, quick, seed) for (_, _, text) in points]
    if executor is None:
        results = [_run_point(j) for j in jobs]
    else:
        results = list(executor.map(_run_point, jobs))
    columns = {"point": np.array([p[0] for p in points], dtype=np.int64)}
    for j, f in enumerate(fields):
        columns[f] = _column([p[1][j] for p in points])
    status = np.empty(len(results), dtype=object)
    status[:] = [r[0] for r in results]
    columns["status"] = status
    out = np.array([r[1] for r in results], dtype=np.float64).reshape(len(results), len(OUTPUTS))
    for k, name in enumerate(OUTPUTS):
        columns[name] = out[:, k].copy()
    error = np.empty(len(results), dtype=object)
    error[:] = [r[2] for r in results]
    columns["error"] = error
    table = SweepTable(columns, title, header, fields)
    try:
        import pandas as pd
    except ImportError:
        return table
    df = pd.DataFrame(dict(table))
    df.attrs.update({"xynr_title": title, "xynr_header": header, "xynr_fields": list(fields)})
    return df


def sweep_csv(table):
    """The text of ``NAME-sweep.csv`` for a table from :func:`sweep` (DataFrame or SweepTable),
    byte for byte what ``xynr sweep`` writes for the same points."""
    if hasattr(table, "attrs") and "xynr_title" in getattr(table, "attrs", {}):
        title, header, fields = table.attrs["xynr_title"], table.attrs["xynr_header"], table.attrs["xynr_fields"]
        cols = {c: table[c].to_numpy() for c in table.columns}
    else:
        title, header, fields = table.title, table.header, table.fields
        cols = table

    def py(v):
        # numpy scalars and arrays back to the Python values the grid gave
        return v.tolist() if hasattr(v, "tolist") else v

    rows = []
    for i in range(len(cols["point"])):
        values = [py(cols[f][i]) for f in fields]
        outputs = [float(cols[name][i]) for name in OUTPUTS]
        rows.append((int(cols["point"][i]), values, str(cols["status"][i]), outputs, str(cols["error"][i])))
    return _xynr.sweep_csv(title, header, rows)

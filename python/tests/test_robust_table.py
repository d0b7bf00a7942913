"""Python refuses the same [robust] tables as the library and the CLI (the shared case list,
runtime/tests/data/bad_robust_tables.toml, which runtime/tests/robust_table.rs also reads), with
an InputError naming the field."""

import re

import pytest

import xynr


def cases(root):
    text = (root / "runtime" / "tests" / "data" / "bad_robust_tables.toml").read_text()
    # the file is a list of [[case]] tables with two plain strings each (no escapes): read
    # without tomllib, which Python 3.9 and 3.10 lack
    tables = re.findall(r'^table = "(.*)"$', text, re.M)
    fields = re.findall(r'^field = "(.*)"$', text, re.M)
    assert len(tables) == len(fields) >= 10
    return list(zip(tables, fields))


def test_every_bad_robust_table_is_refused_naming_its_field(root):
    base = (root / "scenarios" / "paper-tracking-gravity.toml").read_text()
    xynr.Scenario.from_toml(base + "\n[robust]\nthreshold = 0.02\npoints = 7\n")
    for table, field in cases(root):
        with pytest.raises(xynr.InputError, match=re.escape(field)):
            xynr.Scenario.from_toml(base + "\n[robust]\n" + table + "\n")


def test_auto_poles_are_none_until_resolved(root):
    sc = xynr.Scenario.from_file(root / "scenarios" / "via-points.toml")
    assert sc.poles is None
    c = sc.check()
    assert c.feasible and c.poles and all(p < 0.0 for p in c.poles)
    assert any(line.startswith("track.poles = auto") for line in c.auto)
    given = xynr.Scenario.from_file(root / "scenarios" / "paper-tracking-gravity.toml")
    assert given.poles and given.check().poles == given.poles

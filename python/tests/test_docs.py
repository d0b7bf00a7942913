"""The shell commands of docs/python.md (and the Python lines of the README and docs/real-arm.md)
run and do what they say.

`pip install ./python` lines are the CI step that installed the package this suite imports, so
they are checked to be exactly that command, not run again; every `python ...` line is run with
this interpreter in a scratch directory that sees the repository's scenarios/ and python/.
"""

import re
import shlex
import subprocess
import sys

import pytest

from conftest import ROOT


def shell_lines(path):
    lines, on = [], False
    for line in path.read_text().splitlines():
        t = line.strip()
        if t.startswith("```"):
            on = t == "```sh"
            continue
        if on and t:
            lines.append(t.split(" #")[0].strip())
    return lines


DOC_LINES = shell_lines(ROOT / "docs" / "python.md")
README_LINES = [line for line in shell_lines(ROOT / "README.md") if line.startswith(("python ", "pip "))]
# docs/real-arm.md's Python lines (its cargo lines are runtime/tests/readme.rs's)
ARM_LINES = [line for line in shell_lines(ROOT / "docs" / "real-arm.md") if line.startswith("python ")]


def test_readme_has_the_python_commands():
    assert README_LINES[0] == "pip install ./python" and len(README_LINES) >= 2


def test_docs_have_the_three_commands():
    assert DOC_LINES[0] == "pip install ./python"
    assert any("Scenario.from_file('scenarios/paper-tracking-gravity.toml').run().status" in c for c in DOC_LINES)
    assert any(c.startswith("python python/examples/paper.py") for c in DOC_LINES)


@pytest.mark.parametrize("line", sorted(set(DOC_LINES + README_LINES + ARM_LINES)))
def test_command(line, tmp_path):
    if line.startswith("pip install"):
        assert re.fullmatch(r'pip install (\./python|"\./python\[\w+\]")', line), line
        return
    argv = shlex.split(line)
    assert argv[0] == "python", f"a shell line of docs/python.md that this test cannot run: {line}"
    (tmp_path / "scenarios").symlink_to(ROOT / "scenarios")
    (tmp_path / "python").symlink_to(ROOT / "python")
    r = subprocess.run([sys.executable] + argv[1:], cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    if "run().status" in line:
        assert r.stdout == "ok\n"
    for word in argv:
        if word.endswith(".png"):
            assert (tmp_path / word).stat().st_size > 0

"""The interactive pages in a real browser: Debian's Chromium, headless, driven over the DevTools
protocol by Playwright (no browser download; `.ci/run` installs both).

The four paper runs are written once by `xynr paper` (with plots), a robustness sweep by
`xynr robust --quick` on a coarse scenario; each page is opened from file:// and checked against
the run's CSV: no console error or failed request, the slider draws the arm at the CSV's row,
every plot has its series, the comparison page overlays two runs, the sweep's trials hover, and
each page's screenshot has ink in its plot areas.

The CLI is `$XYNR_CLI` (a command line), else target/debug/xynr. Screenshots go to
`$XYNR_VIEW_SHOTS` (default: a temporary directory); `$XYNR_DOCS_SHOT`, when set, is where the
screenshot for docs/figures.md is written.
"""

import csv
import io
import os
import pathlib
import shlex
import subprocess

import pytest
from PIL import Image
from playwright.sync_api import sync_playwright

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAPER = [
    "paper-planning-no-gravity",
    "paper-tracking-no-gravity",
    "paper-planning-gravity",
    "paper-tracking-gravity",
]
CHROMIUM = os.environ.get("XYNR_CHROMIUM", "/usr/bin/chromium")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
MB = 1_000_000


def cli():
    default = str(ROOT / "target" / "debug" / "xynr")
    return shlex.split(os.environ.get("XYNR_CLI", default))


@pytest.fixture(scope="session")
def paper_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("view-paper")
    subprocess.run(cli() + ["paper", "--out", str(out)], cwd=ROOT, check=True, capture_output=True)
    return out


@pytest.fixture(scope="session")
def robust_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("view-robust")
    text = (ROOT / "scenarios" / "paper-tracking-gravity.toml").read_text().replace("dt = 0.001", "dt = 0.01")
    text += "\n[robust]\npoints = 2\nquick_points = 2\nnoise_repetitions = 2\npush_repetitions = 1\n"
    scen = out / "coarse.toml"
    scen.write_text(text)
    subprocess.run(cli() + ["robust", str(scen), "--quick", "--out", str(out / "o")], cwd=ROOT, check=True, capture_output=True)
    return out / "o"


@pytest.fixture(scope="session")
def shots(tmp_path_factory):
    d = os.environ.get("XYNR_VIEW_SHOTS")
    p = pathlib.Path(d) if d else tmp_path_factory.mktemp("view-shots")
    p.mkdir(parents=True, exist_ok=True)
    return p


@pytest.fixture(scope="session")
def browser():
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


class Page:
    """A page opened from file://, recording console errors, page errors and failed or
    non-file requests."""

    def __init__(self, browser, path):
        self.ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
        self.page = self.ctx.new_page()
        self.problems = []
        self.page.on("console", lambda m: m.type == "error" and self.problems.append(f"console: {m.text}"))
        self.page.on("pageerror", lambda e: self.problems.append(f"page error: {e}"))
        self.page.on("requestfailed", lambda r: self.problems.append(f"request failed: {r.url}"))
        self.page.on("request", lambda r: r.url.startswith("file://") or self.problems.append(f"network: {r.url}"))
        self.page.goto(pathlib.Path(path).resolve().as_uri())
        self.page.wait_for_function("window.xynrView && window.xynrView.ready")
        # from navigation start to the first drawing done (ms), as the page measured it
        self.ready_ms = self.page.evaluate("window.xynrView.readyAt")
        self.page.wait_for_function("window.xynrView.state().complete !== false")

    def state(self):
        return self.page.evaluate("window.xynrView.state()")

    def close(self):
        assert self.problems == [], self.problems
        self.ctx.close()


def shoot(p, path):
    """A screenshot of the whole page and the state it shows: the window is made as tall as the
    page first (so nothing is scrolled or lazily drawn), and every plot is drawn before it."""
    page = p.page
    page.evaluate("window.scrollTo(0, 0)")
    height = page.evaluate("document.documentElement.scrollHeight")
    page.set_viewport_size({"width": 1400, "height": height})
    page.wait_for_function("window.xynrView.state().complete !== false")
    s = p.state()
    png = page.screenshot(path=str(path))
    page.set_viewport_size({"width": 1400, "height": 1000})
    return s, png


def read_csv(path):
    """Header and float rows of a run's CSV (comment lines skipped)."""
    with open(path) as f:
        lines = [l for l in f if not l.startswith("#") and l.strip()]
    r = csv.reader(lines)
    head = next(r)
    return head, [[float(v) for v in row] for row in r]


def ink(png, area, dpr=1.0):
    """Coloured (not white, grey or black) pixels of a screenshot inside the CSS-pixel `area`."""
    im = Image.open(io.BytesIO(png)).convert("RGB")
    box = tuple(int(round(v * dpr)) for v in (area["x"], area["y"], area["x"] + area["w"], area["y"] + area["h"]))
    crop = im.crop(box)
    return sum(1 for p in list(crop.getdata()) if max(p) - min(p) > 40)


def slide_to(page, t):
    """Moves the time slider as a user does (its value, then an input event)."""
    page.eval_on_selector("#slider", "(e, t) => { e.value = String(t); e.dispatchEvent(new Event('input', {bubbles: true})); }", t)


def expected_plots(head, n):
    """Plot id -> series labels the page must show, from the CSV's columns."""
    pairs = lambda names: [x for a in names for x in (a, a + " nominal")]
    return {
        "base": pairs(["x0", "y0"]),
        "angles": pairs([f"θ{i}" for i in range(1, n + 1)]),
        "rates": ["dx0/dt", "dy0/dt"] + [f"dθ{i}/dt" for i in range(1, n + 1)],
        "accel": pairs(["a_x", "a_y"]),
        "u": ["u_x", "u_y"],
        "force": ["F_x", "F_y"],
        "error": ["|e|", "e_x", "e_y"],
        "margins": [f"|ζ{i}^(0)| nominal" for i in range(1, n)] + pairs([f"|ζ{n}^(0)|"]),
    }


@pytest.mark.parametrize("name", PAPER)
def test_paper_page(browser, paper_out, shots, name):
    view = paper_out / name / "view.html"
    size = view.stat().st_size
    assert size < 2 * MB, f"{name}: view.html is {size} bytes"
    head, rows = read_csv(paper_out / f"{name}.csv")
    col = {h: k for k, h in enumerate(head)}
    n = sum(1 for h in head if h.startswith("th") and h[2:].isdigit())
    p = Page(browser, view)
    print(f"{name}: {size / MB:.2f} MB, interactive after {p.ready_ms:.0f} ms")
    page = p.page
    s = p.state()
    assert s["mode"] == "run" and len(s["runs"]) == 1
    end = s["end"]
    assert abs(end - rows[-1][0]) < 1e-12

    # the slider puts the arm at the CSV's configuration of the nearest frame
    frame_dt = None
    for target in [0.0, 3.2, 0.5 * end, 7.77, end]:
        slide_to(page, target)
        r = p.state()["runs"][0]
        row = rows[r["row"]]
        assert row[0] == r["t"], (target, row[0], r["t"])
        # frames are every k-th row, k the smallest stride giving at most 2000 (docs/figures.md)
        stride = -(-len(rows) // 1999)
        frame_dt = frame_dt or (rows[stride][0] - rows[0][0])
        assert abs(r["t"] - target) <= frame_dt / 2 + 1e-12, (target, r["t"])
        cfg = r["config"]
        assert [cfg["x0"], cfg["y0"], cfg["q1"], cfg["q2"]] == [row[col[c]] for c in ("x0", "y0", "q1", "q2")]
        assert cfg["th"] == [row[col[f"th{i}"]] for i in range(1, n + 1)]
        # what is drawn: P0 at (x0, y0) and the chain's end at the CSV's CP_n (an independent column)
        joints = r["joints"]
        assert len(joints) == n + 1
        assert joints[0] == [row[col["x0"]], row[col["y0"]]]
        assert joints[-1] == pytest.approx([row[col["cpx"]], row[col["cpy"]]], abs=1e-9)
        assert r["cpRef"] == [row[col["cpx_ref"]], row[col["cpy_ref"]]]
        assert r["actuated"][-1] == joints[0]

    # keys: arrows step one frame, space plays and pauses
    slide_to(page, 3.2)
    page.locator("body").click(position={"x": 5, "y": 5})
    before = p.state()["runs"][0]["row"]
    page.keyboard.press("ArrowRight")
    after = p.state()["runs"][0]["row"]
    assert after > before
    page.keyboard.press("ArrowLeft")
    assert p.state()["runs"][0]["row"] == before
    page.keyboard.press(" ")
    assert p.state()["playing"]
    page.wait_for_timeout(300)
    page.keyboard.press(" ")
    s = p.state()
    assert not s["playing"] and s["t"] > 3.2
    page.select_option("#speed", "5")
    assert p.state()["speed"] == 5

    # every plot has its series, thinned to at most 2000 points, each drawn
    want = expected_plots(head, n)
    got = {q["id"]: q for q in s["plots"]}
    for pid, labels in want.items():
        assert pid in got, f"{name}: no plot {pid}"
        have = [x["label"] for x in got[pid]["series"]]
        assert have == labels, (pid, have)
        for x in got[pid]["series"]:
            assert 2 <= x["points"] <= 2000 and x["drawn"] >= 2, (pid, x)
    assert got["error"]["log"], "the CP error plot opens on a log scale"
    # the thinning keeps each series' extremes: the page's x0 peak is the CSV's
    x0 = page.evaluate("window.xynrView.series('base', 'x0')")
    assert max(x0) == pytest.approx(max(r[col["x0"]] for r in rows), rel=1e-6)
    assert min(x0) == pytest.approx(min(r[col["x0"]] for r in rows), rel=1e-6, abs=1e-9)

    # hover: the readout gives the value at the cursor, actual and nominal
    area = got["base"]["area"]
    page.mouse.move(area["x"] + area["w"] * 0.4, area["y"] + area["h"] / 2)
    text = page.locator('section[data-id="base"] .readout').inner_text()
    assert "hover t =" in text and "nominal" in text, text
    page.mouse.move(2, 2)

    # toggling a series hides it
    page.locator('section[data-id="base"] input[data-label="y0 nominal"]').uncheck()
    y0n = [x for x in p.state()["plots"][0]["series"] if x["label"] == "y0 nominal"][0]
    assert not y0n["visible"] and y0n["drawn"] == 0
    page.locator('section[data-id="base"] input[data-label="y0 nominal"]').check()
    page.locator('section[data-id="error"] input.log').uncheck()
    assert not [q for q in p.state()["plots"] if q["id"] == "error"][0]["log"]
    page.locator('section[data-id="error"] input.log').check()

    # the screenshot: ink in the arm view and in every plot's area
    slide_to(page, 0.5 * end)
    s, png = shoot(p, shots / f"{name}.png")
    assert ink(png, s["arm"]) > 300, "arm view is blank"
    for q in s["plots"]:
        assert ink(png, q["area"]) > 150, f"{name}: plot {q['id']} is blank"
    if name == "paper-tracking-no-gravity" and os.environ.get("XYNR_DOCS_SHOT"):
        slide_to(page, 2.0)
        page.screenshot(path=os.environ["XYNR_DOCS_SHOT"], clip={"x": 0, "y": 0, "width": 1400, "height": 880})
    p.close()


def test_comparison_overlays_two_runs(browser, paper_out, shots):
    index = (paper_out / "index.html").read_text()
    assert 'href="compare.html"' in index
    for name in PAPER:
        assert f'href="{name}/view.html"' in index
    p = Page(browser, paper_out / "compare.html")
    print(f"compare.html: {(paper_out / 'compare.html').stat().st_size / MB:.2f} MB, interactive after {p.ready_ms:.0f} ms")
    page = p.page
    page.select_option("#runA", label="paper-planning-gravity")
    page.select_option("#runB", label="paper-tracking-gravity")
    slide_to(page, 1.5)
    s, png = shoot(p, shots / "compare.png")
    assert [r["name"] for r in s["runs"]] == ["paper-planning-gravity", "paper-tracking-gravity"]
    # one timeline: both runs at the frame nearest the same t
    assert s["runs"][0]["t"] == pytest.approx(1.5, abs=0.005) and s["runs"][1]["t"] == pytest.approx(1.5, abs=0.005)
    for q in s["plots"]:
        runs = {x["run"] for x in q["series"] if x["drawn"] >= 2}
        assert runs == {"paper-planning-gravity", "paper-tracking-gravity"}, (q["id"], runs)
    assert ink(png, s["arm"]) > 300
    for q in s["plots"]:
        assert ink(png, q["area"]) > 150, f"compare: plot {q['id']} is blank"
    # any other two runs
    page.select_option("#runA", label="paper-planning-no-gravity")
    page.select_option("#runB", label="paper-tracking-no-gravity")
    assert [r["name"] for r in p.state()["runs"]] == ["paper-planning-no-gravity", "paper-tracking-no-gravity"]
    p.close()


def test_robust_page(browser, robust_out, shots):
    view = robust_out / "paper-tracking-gravity-robust" / "view.html"
    index = (robust_out / "index.html").read_text()
    assert 'href="paper-tracking-gravity-robust/view.html"' in index
    with open(robust_out / "paper-tracking-gravity-robust.csv") as f:
        trials = list(csv.DictReader(f))
    p = Page(browser, view)
    page = p.page
    s = p.state()
    crits = sorted({q["criterion"] for q in s["plots"]})
    assert crits == sorted({t["criterion"] for t in trials})
    assert sum(len(q["points"]) for q in s["plots"]) == len(trials)
    _, png = shoot(p, shots / "robust.png")
    for q in s["plots"]:
        assert ink(png, q["area"]) > 20, f"robust: {q['criterion']} plot is blank"
        pt = q["points"][0]
        # the mouse moves in window coordinates: scroll the point into the window first
        page.evaluate("y => window.scrollTo(0, Math.max(0, y - 300))", pt["y"])
        sy = page.evaluate("window.scrollY")
        page.mouse.move(pt["x"], pt["y"] - sy)
        tip = p.state()["tip"]
        assert tip and f'{pt["parameter"]} = ' in tip, (tip, pt)
        shown = tip.split(f'{pt["parameter"]} = ', 1)[1].split(",", 1)[0]
        assert float(shown) == pt["value"], (tip, pt)
        assert ("success" if pt["success"] else "failure") in tip
    p.close()

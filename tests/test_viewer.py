"""The interactive viewer (``apfplan.io.viewer``): figure contents, and a real browser.

The browser test loads ``view.html`` of a real ``plan`` dir and a real ``swarm`` dir in
headless Chromium with networking off (every request goes to a dead proxy), so the
page can only work from the plotly.js embedded in the file. A small script injected
into a copy of each page records JavaScript errors, the plot's trace count and the
resources the page fetched into a ``<pre id="apfplan-status">`` element, which
``--dump-dom`` prints; the same run saves a screenshot.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("plotly")

from apfplan.cli import main
from apfplan.io import viewer
from apfplan.scenario.schema import load_scenario

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: one browser run may take this long before it is killed, s
BROWSER_TIMEOUT = 90

# --------------------------------------------------------------------------- result dirs


@pytest.fixture(scope="module")
def plan_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("plan")
    assert main(["plan", "paper", "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="module")
def swarm_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fleet with static and moving obstacles (swarm-demo), flown briefly."""
    out = tmp_path_factory.mktemp("swarm")
    assert main(["swarm", "swarm-demo", "--duration", "4", "--out", str(out)]) in (0, 1)
    return out


@pytest.fixture(scope="module")
def compare_dir(plan_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A compare-style dir from the plan run's files (two planners, same trajectory)."""
    out = tmp_path_factory.mktemp("compare")
    summary = json.loads((plan_dir / "result.json").read_text())
    for name in ("traditional", "improved"):
        shutil.copy(plan_dir / "trajectory.csv", out / f"trajectory-{name}.csv")
    traditional = {**summary, "planner": "traditional", "rrt": None}
    (out / "result.json").write_text(json.dumps({"traditional": traditional, "improved": summary}))
    return out


# --------------------------------------------------------------------------- the figure


def test_importing_the_viewer_does_not_import_plotly() -> None:
    code = "import sys, apfplan.io.viewer; sys.exit('plotly' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_missing_plotly_raises_viewer_unavailable(
    plan_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "plotly.graph_objects", None)  # import -> ImportError
    with pytest.raises(viewer.ViewerUnavailable, match=r"install apfplan\[viewer\]"):
        viewer.build_figure(plan_dir)
    assert issubclass(viewer.ViewerUnavailable, ImportError)


def test_plan_figure(plan_dir: Path) -> None:
    fig = viewer.build_figure(plan_dir)
    names = [t.name for t in fig.data]
    # paper: 2 spheres, 3 boxes, 2 cylinders -> 3 mesh traces; RRT path, waypoints
    # (saved by `plan`); trajectory; start, goal
    assert len(fig.data) == viewer.expected_trace_count(plan_dir) == 8
    assert [t.type for t in fig.data[:3]] == ["mesh3d"] * 3
    assert names[3:5] == ["RRT path", "waypoints"]
    assert names[5].startswith("trajectory (reached")
    assert names[6:] == ["start", "goal"]
    assert all(t.opacity == pytest.approx(0.3) for t in fig.data[:3])
    assert fig.layout.scene.xaxis.title.text == "x (m)"
    assert fig.layout.scene.aspectmode == "manual"
    assert not fig.frames
    assert fig.layout.meta["apfplan"]["notes"] == []


def test_hover_shows_time_speed_and_clearance(plan_dir: Path) -> None:
    fig = viewer.build_figure(plan_dir)
    track = next(t for t in fig.data if t.customdata is not None)
    for word in ("t = ", " s", "speed", "m/s", "clearance", " m"):
        assert word in track.hovertemplate
    rows = np.loadtxt(plan_dir / "trajectory.csv", delimiter=",", skiprows=1)
    custom = np.asarray(track.customdata, dtype=np.float64)
    assert custom.shape == (len(rows), 3)
    np.testing.assert_allclose(custom[:, 0], rows[:, 0], atol=1e-5)
    np.testing.assert_allclose(custom[:, 1], np.linalg.norm(rows[:, 4:7], axis=1), atol=1e-5)
    expected = load_scenario("paper").world.signed_distance(rows[:, 1:4])[0]
    np.testing.assert_allclose(custom[:, 2], expected, atol=1e-4)


def test_saved_rrt_path_and_waypoints_are_drawn(plan_dir: Path, tmp_path: Path) -> None:
    run = tmp_path / "run"
    shutil.copytree(plan_dir, run)
    (run / "rrt_path.csv").write_text("x,y,z\n1,1,1\n5,5,7\n9,9,9\n")
    (run / "waypoints.csv").write_text("x,y,z\n5,5,7\n")
    fig = viewer.build_figure(run)
    assert len(fig.data) == viewer.expected_trace_count(run) == 8
    assert [t.name for t in fig.data[3:5]] == ["RRT path", "waypoints"]
    assert fig.layout.meta["apfplan"]["notes"] == []


def test_compare_figure_has_one_trace_per_planner(compare_dir: Path) -> None:
    fig = viewer.build_figure(compare_dir)
    assert len(fig.data) == viewer.expected_trace_count(compare_dir) == 3 + 2 + 2
    tracks = {t.name.split()[0]: t for t in fig.data if t.customdata is not None}
    assert set(tracks) == {"traditional", "improved"}
    assert tracks["traditional"].line.dash == "dot"
    assert tracks["improved"].line.dash == "solid"
    # legend in run order, whatever the drawing order
    assert tracks["traditional"].legendrank < tracks["improved"].legendrank


def test_fleet_figure_is_animated(swarm_dir: Path) -> None:
    fig = viewer.build_figure(swarm_dir)
    scenario = load_scenario("swarm-demo")
    n_uav = len(scenario.uavs)
    # 2 obstacle kinds, RRT paths, waypoints, 6 UAV tracks, starts, goals, moving tracks,
    # UAVs, trails, moving
    assert len(fig.data) == viewer.expected_trace_count(swarm_dir) == 2 + 2 + n_uav + 2 + 4
    steps = json.loads((swarm_dir / "result.json").read_text())["steps"]
    assert 1 < len(fig.frames) <= min(steps, viewer.MAX_FRAMES)
    animated = fig.frames[0].traces
    assert list(animated) == list(range(len(fig.data) - 3, len(fig.data)))
    assert [fig.data[i].name for i in animated[:1]] == ["UAVs (now)"]
    assert fig.layout.sliders[0].steps[-1].label == f"{4.0:.2f}"
    assert [b.label for b in fig.layout.updatemenus[0].buttons] == ["▶ play", "❚❚ pause"]
    tracks = [t for t in fig.data if t.customdata is not None]
    assert "to moving obstacles" in tracks[0].hovertemplate


# a file scenario (not a built-in): two UAVs, a moving sphere and a moving box, no statics
MOVING_YAML = """\
name: moving-pair
bounds: {min: [0, 0, 0], max: [20, 20, 10]}
clearance: 0.2
uavs:
  - {start: [1, 10, 5], goal: [19, 10, 5]}
  - {start: [10, 1, 5], goal: [10, 19, 5]}
separation: {d_min: 1.5, d_max: 6.0}
moving_obstacles:
  - {type: sphere, center: [15, 15, 5], radius: 0.8, velocity: [0.5, 0, 0], motion: linear}
  - {type: box, min: [4, 14, 1], max: [5, 16, 3], velocity: [0, -0.3, 0], motion: linear}
seed: 3
"""


def test_a_file_scenario_is_found_given_or_saved_in_the_dir(tmp_path: Path) -> None:
    scenario = tmp_path / "pair.yaml"
    scenario.write_text(MOVING_YAML)
    out = tmp_path / "run"
    assert main(["swarm", str(scenario), "--duration", "2", "--out", str(out)]) in (0, 1)
    # no static obstacles; RRT paths, waypoints, 2 UAV tracks, starts, goals, moving
    # tracks, UAVs, trails, moving
    expected = 2 + 2 + 2 + 1 + 3
    # result.json records the file (absolute path): found while it exists
    fig = viewer.build_figure(out)
    assert len(fig.data) == viewer.expected_trace_count(out) == expected
    tracks = [t for t in fig.data if t.customdata is not None]
    assert "no static obstacles" in tracks[0].hovertemplate
    moving = fig.data[-1]
    assert moving.type == "mesh3d"
    assert len(moving.x) == 42 + 8  # the sphere's icosphere and the box's corners
    # moved away: the name alone is no built-in
    moved = scenario.rename(tmp_path / "moved.yaml")
    with pytest.raises(viewer.ViewerError, match="--scenario FILE"):
        viewer.build_figure(out)
    assert len(viewer.build_figure(out, scenario=moved).data) == expected
    shutil.copy(moved, out / "scenario.yaml")  # saved with the run: found alone
    assert len(viewer.build_figure(out).data) == expected


def test_frames_are_capped(swarm_dir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(viewer, "MAX_FRAMES", 10)
    fig = viewer.build_figure(swarm_dir)
    assert len(fig.frames) == 10
    assert len(fig.layout.sliders[0].steps) == 10


def test_wrong_scenario_is_refused(plan_dir: Path) -> None:
    # by name: a file or built-in name whose scenario is not the run's
    with pytest.raises(viewer.ViewerError, match="is scenario 'sealed', but the run was of"):
        viewer.build_figure(plan_dir, scenario="sealed")
    # a Scenario object is used as given, and checked against the trajectory
    with pytest.raises(viewer.ViewerError, match="does not start at the start"):
        viewer.build_figure(plan_dir, scenario=load_scenario("sealed"))
    # same start, other goal: the run's end (reached) is not at this scenario's goal
    with pytest.raises(viewer.ViewerError, match=r"from the goal .* says reached"):
        viewer.build_figure(plan_dir, scenario=load_scenario("forest-20"))
    with pytest.raises(viewer.ViewerError, match=r"1 UAV\(s\), but scenario 'crossing'"):
        viewer.build_figure(plan_dir, scenario=load_scenario("crossing"))


def test_not_a_result_dir(tmp_path: Path) -> None:
    with pytest.raises(viewer.ViewerError, match=r"no result\.json"):
        viewer.build_figure(tmp_path)


def test_write_view_is_self_contained(plan_dir: Path) -> None:
    path = viewer.write_view(plan_dir)
    assert path == plan_dir / "view.html"
    text = path.read_text()
    assert "<script src=" not in text  # plotly.js is inline, nothing is fetched
    assert "Plotly.newPlot" in text
    assert path.stat().st_size < 8_000_000


# --------------------------------------------------------------------------- the browser

#: before any other script: collect errors (uncaught, rejected promises, console.error)
_HEAD = """<script>
window.__apfErrors = [];
window.addEventListener("error", function (e) { window.__apfErrors.push("error: " + e.message); });
window.addEventListener("unhandledrejection", function (e) {
  window.__apfErrors.push("unhandled rejection: " + String(e.reason));
});
(function () {
  var original = console.error;
  console.error = function () {
    var text = Array.prototype.map.call(arguments, String).join(" ");
    window.__apfErrors.push("console.error: " + text);
    return original.apply(console, arguments);
  };
})();
</script>"""

#: after the plot: fit the window, step to the last frame (if any), try the network. The
#: status is rewritten at every stage (a partial one tells where a run stopped); a
#: keep-alive timer makes virtual time advance in small steps while the page waits for
#: rendering, so that the budget does not run out at once.
_TAIL = """<script>
(function () {
  var status = {errors: window.__apfErrors, stages: [], done: false};
  var pre = document.createElement("pre");
  pre.id = "apfplan-status";
  document.body.appendChild(pre);
  var keepAlive = setInterval(function () {}, 20);
  function mark(stage) {
    status.stages.push(stage);
    pre.textContent = JSON.stringify(status);
  }
  function finish(stage) {
    if (status.done) { return; }
    status.done = true;
    clearInterval(keepAlive);
    mark(stage);
  }
  setTimeout(function () { finish("gave up waiting"); }, 200000);
  mark("started");
  var timer = setInterval(function () {
    var gd = document.querySelector(".js-plotly-plot");
    if (!(gd && gd._fullLayout)) { return; }
    clearInterval(timer);
    status.plotly = typeof Plotly === "undefined" ? null : Plotly.version;
    status.traces = gd.data.length;
    var frames = gd._transitionData ? gd._transitionData._frames : [];
    status.frames = frames.length;
    mark("plotted");
    Plotly.Plots.resize(gd).then(function () {
      mark("resized");
      if (!frames.length) { return null; }
      var last = frames[frames.length - 1].name;
      var opts = {mode: "immediate", frame: {duration: 0, redraw: true}, transition: {duration: 0}};
      return Plotly.animate(gd, [last], opts).then(function () {
        status.animated_to = last;
        mark("animated");
      });
    }).then(function () {
      // what the page fetched (nothing, if self-contained), then a probe of the network
      status.resources = performance.getEntriesByType("resource").map(function (r) {
        return r.name;
      });
      return fetch("http://example.com/", {cache: "no-store"}).then(
        function () { status.network = "reachable"; },
        function () { status.network = "blocked"; });
    }).catch(function (e) {
      status.errors.push("test script: " + e);
    }).then(function () {
      setTimeout(function () { finish("done"); }, 300);  // let the last frame be drawn
    });
  }, 50);
})();
</script>"""


def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").is_file() else None


def _browser_command(chromium: str, page: Path, work: Path) -> list[str]:
    return [
        chromium,
        "--headless",
        "--no-sandbox",  # root in containers / CI
        "--disable-gpu",
        "--enable-unsafe-swiftshader",  # software WebGL for the 3D scene (trusted local page)
        "--hide-scrollbars",
        "--mute-audio",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-extensions",
        "--disable-sync",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-default-apps",
        f"--user-data-dir={work / 'profile'}",
        # networking off: every request goes to a dead proxy, loopback included
        "--proxy-server=127.0.0.1:9",
        "--proxy-bypass-list=<-loopback>",
        "--virtual-time-budget=300000",
        "--window-size=1000,800",
        f"--screenshot={work / 'screenshot.png'}",
        "--dump-dom",
        page.as_uri(),
    ]


def _instrumented_copy(view: Path, work: Path) -> Path:
    text = view.read_text()
    assert text.count("<head>") == 1 and text.count("</body>") == 1
    page = work / "page.html"
    page.write_text(
        text.replace("<head>", "<head>" + _HEAD, 1).replace("</body>", _TAIL + "</body>", 1)
    )
    return page


@pytest.fixture(scope="module")
def browser_runs(
    plan_dir: Path, swarm_dir: Path, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, dict[str, Any]]:
    """Both views rendered in headless Chromium (in parallel); status and files per run."""
    chromium = _chromium()
    if chromium is None:
        pytest.skip("no Chromium found: install Debian's chromium to run the browser test")
    runs: dict[str, dict[str, Any]] = {}
    procs: dict[str, subprocess.Popen[str]] = {}
    for name, result_dir in (("plan", plan_dir), ("swarm", swarm_dir)):
        work = tmp_path_factory.mktemp(f"browser-{name}")
        view = viewer.write_view(result_dir)
        page = _instrumented_copy(view, work)
        runs[name] = {
            "expected": viewer.expected_trace_count(result_dir),
            "frames": len(viewer.build_figure(result_dir).frames),
            "screenshot": work / "screenshot.png",
            "html_bytes": view.stat().st_size,
        }
        procs[name] = subprocess.Popen(
            _browser_command(chromium, page, work),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,  # its own process group, to end it and its children
        )
    for name, proc in procs.items():
        try:
            out, err = proc.communicate(timeout=BROWSER_TIMEOUT)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
            pytest.fail(f"{name}: Chromium did not finish within {BROWSER_TIMEOUT} s")
        match = re.search(r'<pre id="apfplan-status">(.*?)</pre>', out, re.S)
        assert match, f"{name}: no status in the dumped DOM; Chromium said:\n{err[-3000:]}"
        runs[name]["status"] = json.loads(html.unescape(match.group(1)))
    return runs


@pytest.mark.parametrize("name", ["plan", "swarm"])
def test_page_renders_offline_without_errors(
    browser_runs: dict[str, dict[str, Any]], name: str
) -> None:
    run = browser_runs[name]
    status = run["status"]
    assert status["stages"][-1] == "done", status
    assert status["errors"] == []
    # plotly.js ran from the embedded copy: networking was off and nothing was fetched
    assert status["plotly"]
    assert status["network"] == "blocked"
    assert [r for r in status["resources"] if not r.startswith(("data:", "blob:"))] == []
    assert status["traces"] == run["expected"]


def test_swarm_animation_plays_in_the_browser(browser_runs: dict[str, dict[str, Any]]) -> None:
    status = browser_runs["swarm"]["status"]
    assert status["frames"] == browser_runs["swarm"]["frames"] > 1
    assert status["animated_to"]  # stepped to the last frame without errors
    assert status["errors"] == []


@pytest.mark.parametrize("name", ["plan", "swarm"])
def test_screenshot_is_a_png_with_a_drawing(
    browser_runs: dict[str, dict[str, Any]], name: str
) -> None:
    from matplotlib.image import imread

    shot: Path = browser_runs[name]["screenshot"]
    assert shot.read_bytes()[:8] == PNG_MAGIC
    pixels = imread(shot)[..., :3]
    assert pixels.shape[:2] == (800, 1000)
    # not a blank page: a good share is not white (axes panes, obstacles), some is colour
    assert np.mean(np.any(pixels < 0.98, axis=-1)) > 0.05
    assert np.mean(np.ptp(pixels, axis=-1) > 0.3) > 0.0005

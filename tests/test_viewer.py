"""discoverage.viewer: the self-contained HTML page of a run, checked in a real browser
(headless Chromium over the DevTools protocol, on 127.0.0.1)."""

from __future__ import annotations

import base64
import io
import json
import os
import re
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import discoverage as dc
from discoverage import cli, plot, viewer
from discoverage._chromium import Browser, chromium_path


def page_data(text: str) -> dict[str, Any]:
    m = re.search(r'<script type="application/json" id="data">(.*?)</script>', text, re.S)
    assert m is not None
    data: dict[str, Any] = json.loads(m.group(1))
    return data


def unpack(field: dict[str, Any]) -> np.ndarray:
    dtype = np.dtype({"f32": "<f4", "u16": "<u2", "u8": "u1"}[field["type"]])
    raw = np.frombuffer(zlib.decompress(base64.b64decode(field["data"])), dtype=np.uint8)
    assert field["shuffle"] == dtype.itemsize
    planes = raw.reshape(dtype.itemsize, -1)  # byte-shuffled: the k-th bytes together
    return np.ascontiguousarray(planes.T).view(dtype).ravel()


def small_world() -> dc.Scenario:
    """24 x 16 cells of 0.5 m, walled in, a wall with a gap, a void top right."""
    states = np.ones((16, 24), dtype=np.uint8)
    states[[0, -1], :] = 2
    states[:, [0, -1]] = 2
    states[0:11, 12] = 2
    states[12:, 20:] = 0
    m = dc.Map.from_array(states, 0.5)
    return dc.Scenario(map=m, robots=[[2.0, 2.0], [3.0, 6.0]], vision_radius=2.0, speed=0.3)


def revealed_run() -> dc.RunResult:
    """paper-fig7 with a prior map: two discs at the start, one after iteration 5."""
    sim = dc.Simulation(dc.Scenario.preset("paper-fig7"))
    sim.reveal([[4.0, 4.0], [14.0, 10.0]], 2.0)
    sim.run(max_steps=5)
    sim.reveal([[16.0, 12.0]], 1.5)
    return sim.run()


@pytest.fixture(scope="module")
def fig7() -> dc.RunResult:
    return dc.Simulation(dc.Scenario.preset("paper-fig7")).run()


# --------------------------------------------------------------------------------------------
# The file
# --------------------------------------------------------------------------------------------


def test_the_page_is_one_file_with_no_address_to_fetch(fig7: dc.RunResult) -> None:
    text = viewer.html(fig7)
    assert "<script src" not in text and "<link" not in text
    assert not re.search(r"https?://", text)
    data = page_data(text)
    assert (data["iterations"], data["robots"]) == (53, 5)
    np.testing.assert_array_equal(
        unpack(data["positions"]).reshape(54, 5, 2), fig7.positions.astype(np.float32)
    )
    np.testing.assert_array_equal(
        unpack(data["headings"]).reshape(54, 5), fig7.headings.astype(np.float32)
    )


def test_known_at_counts_the_explored_cells_of_every_iteration(fig7: dc.RunResult) -> None:
    data = page_data(viewer.html(fig7))
    known_at = unpack(data["known_at"])
    kind = unpack(data["kind"])
    free = kind == 1
    counts = [int(np.count_nonzero(free & (known_at <= k))) for k in range(54)]
    assert counts == fig7.explored_cells.tolist()
    assert (known_at[kind == 4] == 0).all() and np.count_nonzero(
        kind == 4
    ) == 1900 - fig7.cells_in_region


def test_to_html_writes_the_file_whole_and_can_refuse_to_replace(
    fig7: dc.RunResult, tmp_path: Path
) -> None:
    path = viewer.to_html(fig7, tmp_path / "runs" / "fig7.html", title="Fig. 7 <run>")
    text = path.read_text(encoding="utf-8")
    assert "<title>Fig. 7 &lt;run&gt;</title>" in text
    assert page_data(text)["title"] == "Fig. 7 <run>"
    hostile = "</script><!--<script>"
    assert page_data(viewer.html(fig7, title=hostile))["title"] == hostile
    assert plot.to_html is viewer.to_html
    with pytest.raises(dc.DiscoverageError):
        viewer.to_html(fig7, path, force=False)
    with pytest.raises(dc.InputError, match=r"^source"):
        viewer.html("paper-fig7")  # type: ignore[arg-type]


def test_cli_run_html_writes_the_viewer(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    args = ["run", "paper-fig7", "--out", str(out), "--max-iterations", "6", "--html"]
    assert cli.main(args) == 0
    assert "run.html" in capsys.readouterr().out
    data = page_data((out / "run.html").read_text(encoding="utf-8"))
    assert data["iterations"] == 6
    assert sorted(p.name for p in out.iterdir()) == sorted([*cli.OUTPUT_FILES, "run.html"])
    assert cli.main(args) == 2  # refuses to overwrite, the page too
    assert "run.html" in capsys.readouterr().err


# --------------------------------------------------------------------------------------------
# In the browser
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    if chromium_path() is None:
        if os.environ.get("DISCOVERAGE_REQUIRE_CHROMIUM"):
            pytest.fail("the viewer tests need Debian's chromium: apt-get install chromium")
        pytest.skip("the viewer tests need Debian's chromium (apt-get install chromium)")
    with Browser(width=1200, height=900) as b:
        yield b


def load(b: Browser, path: Path, iteration: int | None = None) -> None:
    b.errors.clear()
    url = path.resolve().as_uri() + ("" if iteration is None else f"#iteration={iteration}")
    b.open("about:blank")
    b.open(url)
    assert b.evaluate("viewer.ready.then(() => document.body.dataset.status)") == "ready"


@pytest.fixture(scope="module")
def fig7_page(fig7: dc.RunResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return viewer.to_html(fig7, tmp_path_factory.mktemp("viewer") / "fig7.html")


def engine_states(result: dc.RunResult, k: int) -> np.ndarray:
    return plot.snapshot(result, k).states.ravel()


def test_the_page_loads_without_error_at_the_iteration_of_the_hash(
    browser: Browser, fig7_page: Path
) -> None:
    load(browser, fig7_page, 20)
    assert browser.evaluate("viewer.iteration") == 20
    assert browser.evaluate("document.getElementById('label').textContent") == (
        "iteration 20 / 53 · 69.9 % explored"
    )
    assert browser.errors == []


def test_the_page_shows_the_engines_belief_and_cells(
    browser: Browser, fig7: dc.RunResult, fig7_page: Path
) -> None:
    load(browser, fig7_page)
    for k in (0, 20, 53):
        shown = np.array(browser.evaluate(f"viewer.states({k})"))
        np.testing.assert_array_equal(shown, engine_states(fig7, k), err_msg=f"iteration {k}")
    snap = plot.snapshot(fig7, 20)
    cells = browser.evaluate("viewer.cells(20)")
    assert len(cells) == 5
    for mine, theirs in zip(cells, snap.cells):  # from float32 positions: to a micrometre
        assert _area(np.array(mine)) == pytest.approx(_area(theirs), rel=1e-6)
        assert len(mine) == len(theirs)
        np.testing.assert_allclose(np.mean(mine, axis=0), np.mean(theirs, axis=0), atol=1e-5)
    # the dashed edges: each once, none over the outline, as the figures draw them
    region = np.asarray(fig7.scenario.region, dtype=float)
    drawn = plot.voronoi_edges(snap.cells, region)
    assert len(browser.evaluate("viewer.edges(20)")) == len(drawn) > 0


def _area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def _pixel(png: bytes, xy: list[float]) -> tuple[int, int, int]:
    from PIL import Image

    with Image.open(io.BytesIO(png)) as im:
        rgb = im.convert("RGB")
        r, g, b = rgb.getpixel((int(xy[0]), int(xy[1])))  # type: ignore[misc]
    return int(r), int(g), int(b)


def _screen(b: Browser, p: np.ndarray) -> list[float]:
    xy = b.evaluate(f"viewer.toScreen({float(p[0])}, {float(p[1])})")
    box = b.evaluate(
        "(() => { const r = document.getElementById('map').getBoundingClientRect();"
        " return [r.left + 1, r.top + 1]; })()"  # the canvas's 1 px border
    )
    return [xy[0] + box[0], xy[1] + box[1]]


def test_a_screenshot_shows_each_robot_where_the_result_puts_it(
    browser: Browser, fig7: dc.RunResult, fig7_page: Path
) -> None:
    load(browser, fig7_page, 30)
    shot = browser.screenshot()
    colours = viewer.robot_colours(5)
    for i in range(5):
        want = tuple(int(colours[i][k : k + 2], 16) for k in (1, 3, 5))
        got = _pixel(shot, _screen(browser, fig7.positions[30, i]))
        assert max(abs(a - b) for a, b in zip(got, want)) <= 3, f"robot {i}: {got} {want}"
    # where robot 0 stands at iteration 30 there is no robot at iteration 0
    p = fig7.positions[30, 0]
    assert np.min(np.linalg.norm(fig7.positions[0] - p, axis=1)) > 1.0
    browser.evaluate("viewer.show(0)")
    assert _pixel(browser.screenshot(), _screen(browser, p)) != _pixel(shot, _screen(browser, p))


def test_scrubbing_playing_and_hovering_change_what_is_shown(
    browser: Browser, fig7: dc.RunResult, fig7_page: Path
) -> None:
    load(browser, fig7_page, 3)
    moved = browser.evaluate(
        "(() => { const s = document.getElementById('scrub'); s.value = '41';"
        " s.dispatchEvent(new Event('input')); return document.body.dataset.iteration; })()"
    )
    assert moved == "41" and browser.evaluate("viewer.iteration") == 41
    browser.evaluate("location.hash = 'iteration=7'")
    assert browser.evaluate("new Promise((ok) => setTimeout(() => ok(viewer.iteration), 200))") == 7
    after = browser.evaluate(
        "document.getElementById('speed').value = '60'; viewer.play();"
        "new Promise((ok) => setTimeout(() => { viewer.pause(); ok(viewer.iteration); }, 400))"
    )
    assert 7 < after <= 53
    x, y = _screen(browser, fig7.positions[after, 3])
    tip = browser.evaluate(
        f"document.getElementById('map').dispatchEvent(new MouseEvent('mousemove',"
        f" {{clientX: {x}, clientY: {y}}})); document.getElementById('tip').textContent"
    )
    px, py = fig7.positions[after, 3]
    assert tip == (f"robot 3: ({px:.2f}, {py:.2f}) m, heading {fig7.headings[after, 3]:.3f} rad")
    assert browser.errors == []


def test_a_run_with_a_prior_map_is_shown_with_its_revealed_cells(
    browser: Browser, tmp_path: Path
) -> None:
    result = revealed_run()
    load(browser, viewer.to_html(result, tmp_path / "revealed.html"))
    for k in (0, 5, 6, 30):
        shown = np.array(browser.evaluate(f"viewer.states({k})"))
        np.testing.assert_array_equal(shown, engine_states(result, k), err_msg=f"iteration {k}")
    assert browser.errors == []


def test_a_world_with_walls_is_shown_with_its_walls(browser: Browser, tmp_path: Path) -> None:
    result = dc.Simulation(small_world()).run(max_steps=12)
    load(browser, viewer.to_html(result, tmp_path / "walls.html"), 12)
    shown = np.array(browser.evaluate("viewer.states(12)"))
    np.testing.assert_array_equal(shown, engine_states(result, 12))
    # the geodesic cells: every cell's owner as Simulation.paths() gives it
    assert browser.evaluate("document.getElementById('layer-cells').disabled") is False
    for k in (0, 7, 12):
        owners = np.array(browser.evaluate(f"viewer.owners({k})"))
        want = plot.snapshot(result, k, paths=True).owners
        assert want is not None
        np.testing.assert_array_equal(owners, want.ravel(), err_msg=f"iteration {k}")
    assert browser.errors == []


def test_geodesic_cells_over_the_budget_are_left_out_and_said_so(
    browser: Browser, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    result = dc.Simulation(small_world()).run(max_steps=12)
    monkeypatch.setattr(viewer, "OWNER_BUDGET", 24 * 16 * 13 - 1)
    path = viewer.to_html(result, tmp_path / "walls.html")
    data = page_data(path.read_text(encoding="utf-8"))
    assert data["owners"] is None
    assert data["owners_note"].startswith("geodesic cells not drawn: 384 cells x 13 iterations")
    load(browser, path)
    assert browser.evaluate("document.getElementById('layer-cells').disabled") is True
    assert browser.evaluate("viewer.owners(3)") is None
    assert browser.errors == []


def test_cli_run_gif_reports_its_frames_on_a_terminal(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    err = Terminal()
    monkeypatch.setattr("sys.stderr", err)
    out = tmp_path / "run"
    args = ["run", "paper-fig7", "--out", str(out), "--max-iterations", "3", "--gif"]
    assert cli.main(args) == 0
    lines = err.getvalue().split("\r")
    assert [ln.strip() for ln in lines if ln.strip()][-1] == "run.gif: frame 4 / 4"
    quiet = Terminal()
    monkeypatch.setattr("sys.stderr", quiet)
    assert cli.main([*args, "--force", "--no-progress"]) == 0
    assert "frame" not in quiet.getvalue()

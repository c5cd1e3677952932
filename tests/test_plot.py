"""discoverage.plot: the Fig. 3 maxima, snapshots of a run, the figures and the GIF."""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import discoverage as dc
from discoverage import reference

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from conftest import GOLDEN  # noqa: E402

from discoverage import plot  # noqa: E402

PI = math.pi


@pytest.fixture(autouse=True)
def close_figures() -> Iterator[None]:
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def fig3() -> plot.Snapshot:
    return plot.snapshot(dc.Simulation(dc.Scenario.preset("paper-fig3")))


def test_import_discoverage_does_not_import_matplotlib() -> None:
    code = (
        "import sys, discoverage, discoverage.sweep, discoverage.plot, discoverage.reproduce; "
        "import discoverage.cli; print('matplotlib' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"


def test_missing_matplotlib_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "matplotlib.pyplot", None)
    with pytest.raises(ImportError, match=r"discoverage\[plot\]"):
        plot.require_matplotlib()
    with pytest.raises(ImportError, match=r"discoverage\[plot\]"):
        plot.plot_angular_component()


def test_fig3_maxima_for_theta_half_are_minus_pi_4_and_3pi_4(fig3: plot.Snapshot) -> None:
    curve = plot.objective_curve(fig3, theta=0.5)
    np.testing.assert_allclose(curve.top, [-PI / 4, 3 * PI / 4], atol=1e-6)
    assert len(curve.maxima) == 2
    np.testing.assert_allclose(curve.maxima_values[0], curve.maxima_values[1], rtol=1e-12)
    w = fig3.frontier_weights()
    for previous in (-1.0, 0.0, 1.0, 2.5):
        got = dc.best_heading(fig3.positions[0], fig3.frontier, w, previous, 0.5, 2.0, "global")
        assert min(abs(got + PI / 4), abs(got - 3 * PI / 4)) < 1e-6


def test_fig3_maxima_for_theta_two_are_pi_apart_around_pi_4(fig3: plot.Snapshot) -> None:
    # On the 0.1 m grid H has a flat top with small bumps (docs/reproduction.md): the highest
    # maxima are two pairs, each symmetric about pi/4 or -3pi/4, within 0.03 rad of it.
    curve = plot.objective_curve(fig3, theta=2.0)
    top = curve.top
    assert len(top) == 4
    near = top[top > 0]
    far = top[top < 0]
    np.testing.assert_allclose(np.mean(near), PI / 4, atol=1e-6)
    np.testing.assert_allclose(np.mean(far), -3 * PI / 4, atol=1e-6)
    assert np.all(np.abs(near - PI / 4) < 0.03)
    np.testing.assert_allclose(np.sort(far + PI), np.sort(near), atol=1e-6)  # pi apart
    # the engine's coarse-to-fine heading search lands on a bump of one of the flat tops
    w = fig3.frontier_weights()
    for previous in (0.0, 2.0, -2.0):
        got = dc.best_heading(fig3.positions[0], fig3.frontier, w, previous, 2.0, 2.0, "global")
        assert min(abs(got - PI / 4), abs(got + 3 * PI / 4)) < 0.07


def test_fig3_theta_two_maxima_approach_pi_4_as_the_grid_is_refined() -> None:
    errors = []
    for res in (0.1, 0.05, 0.025):
        scenario = dc.Scenario.preset("paper-fig3").replace(resolution=res)
        curve = plot.objective_curve(dc.Simulation(scenario), theta=2.0)
        errors.append(max(abs(x - PI / 4) for x in curve.top if x > 0))
    assert errors[0] > errors[1] > errors[2]
    assert errors[1] < 0.6 * errors[0] and errors[2] < 0.6 * errors[1]  # about halves


def test_density_at_matches_the_reference_on_cell_centres() -> None:
    for name in ("paper-fig7", "paper-fig7f"):
        s = dc.Scenario.preset(name)
        g = reference.make_grid(reference.normalise_region(s.region), s.resolution)
        points = np.column_stack([g.cx.ravel(), g.cy.ravel()])
        np.testing.assert_allclose(
            plot.density_at(s, points), reference.density_values(s.density, g).ravel(), rtol=1e-14
        )
    values = np.arange(38 * 50, dtype=float).reshape(38, 50)
    s = dc.Scenario.preset("paper-fig7").replace(density=values)
    got = plot.density_at(s, np.zeros((3, 2)), indices=[0, 51, 1899])
    assert got.tolist() == [0.0, 51.0, 1899.0]
    with pytest.raises(dc.InputError, match="indices"):
        plot.density_at(s, np.zeros((1, 2)))


def test_snapshot_of_a_result_is_the_state_of_that_iteration(fig7_result: dc.RunResult) -> None:
    sim = dc.Simulation(fig7_result.scenario)
    sim.run(max_steps=20)
    snap = plot.snapshot(fig7_result, 20)
    assert snap.iteration == 20
    assert np.array_equal(snap.states, sim.states)
    assert np.array_equal(snap.positions, fig7_result.positions[20])
    assert snap.trajectories.shape == (21, 5, 2)
    assert np.array_equal(snap.frontier, sim.frontier)
    last = plot.snapshot(fig7_result)
    assert last.iteration == GOLDEN["paper-fig7"]["iterations"]
    assert last.explored_fraction == 1.0 and len(last.frontier) == 0
    with pytest.raises(dc.InputError, match="iteration"):
        plot.snapshot(fig7_result, 54)
    with pytest.raises(dc.InputError, match="iteration"):
        plot.snapshot(sim, 3)


def test_plot_map_draws_states_cells_contours_and_paths(fig7_result: dc.RunResult) -> None:
    _, ax = plt.subplots()
    got = plot.plot_map(fig7_result, 10, ax=ax)
    assert got is ax
    assert len(ax.images) == 1
    image = np.asarray(ax.images[0].get_array())
    states = plot.snapshot(fig7_result, 10).states
    inside = ~plot.world_outside(fig7_result.scenario)
    assert np.array_equal(image[inside], states[inside])  # outside: the outline's fill
    assert ax.collections, "density contours"
    # region outline + per robot: path, start marker, current marker
    assert len(ax.lines) == 1 + 3 * 5
    assert [c.get_gid() for c in ax.collections].count("voronoi") == 1
    assert "iteration 10" in ax.get_title()
    bare = plot.plot_map(
        dc.Simulation(dc.Scenario.preset("paper-fig7f")),
        states=False,
        voronoi=False,
        trajectories=False,
    )
    assert not bare.images and not bare.collections  # phi = 1: no contours, and no warning
    assert len(bare.lines) == 1 + 5


def test_time_optimal_line_starts_at_the_initial_map(fig7_result: dc.RunResult) -> None:
    line = plot.time_optimal_curve(fig7_result, 30)
    cells = fig7_result.cells_in_region
    assert line[0] == pytest.approx(100 * int(fig7_result.explored_cells[0]) / cells)
    assert line[1] - line[0] == pytest.approx(100 * 50 / cells)
    assert line[-1] == 100.0
    ax = plot.plot_coverage([fig7_result, fig7_result], labels=["a", "b"])
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    g = GOLDEN["paper-fig7"]
    assert legend[0] == f"a: 98% at {g['iterations_to_98']}, 100% at {g['iterations']}"
    assert legend[-1] == "time-optimal (50 cells/iteration)"


def test_plot_objective_marks_the_maxima(fig3: plot.Snapshot) -> None:
    ax = plot.plot_objective(fig3, theta=0.5)
    labels = sorted(t.get_text() for t in ax.texts)
    assert labels == ["-π/4", "3π/4"]
    ax2 = plot.plot_objective(fig3, theta=2.0)
    assert sorted(t.get_text() for t in ax2.texts) == ["-3π/4 ± 0.02", "π/4 ± 0.02"]


def test_animate_writes_a_gif_with_the_last_iteration(tmp_path: Path) -> None:
    result = dc.Simulation(dc.Scenario.preset("paper-fig7")).run()
    path = tmp_path / "run.gif"
    frames = plot.animate(result, path, max_frames=10, dpi=30, figsize=(3, 2.5))
    assert frames == 10  # iterations 0, 6, ..., 48 and 53
    data = path.read_bytes()
    assert data[:6] == b"GIF89a"
    from PIL import Image

    with Image.open(path) as im:
        assert im.n_frames == 10


def test_cli_run_gif_writes_the_animation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from discoverage import cli

    out = tmp_path / "run"
    args = ["run", "paper-fig7", "--out", str(out), "--max-iterations", "4", "--gif"]
    assert cli.main(args) == 0
    assert "run.gif" in capsys.readouterr().out
    from PIL import Image

    with Image.open(out / "run.gif") as im:
        assert im.n_frames == 5  # iterations 0..4
    assert sorted(p.name for p in out.iterdir()) == sorted([*cli.OUTPUT_FILES, "run.gif"])
    assert cli.main(args) == 2  # refuses to overwrite, the GIF too
    assert "run.gif" in capsys.readouterr().err


def test_animate_a_simulation_shows_its_iterations_so_far(tmp_path: Path) -> None:
    sim = dc.Simulation(dc.Scenario.preset("paper-fig6"))
    sim.run(max_steps=2)
    assert plot.animate(sim, tmp_path / "a.gif", dpi=20, figsize=(2, 2)) == 3
    assert sim.iteration == 2  # the simulation itself is not moved on


# --------------------------------------------------------------------------------------------
# Worlds with walls
# --------------------------------------------------------------------------------------------


def _hex(colour: str, alpha: int = 255) -> list[int]:
    c = colour.lstrip("#")
    return [int(c[k : k + 2], 16) for k in (0, 2, 4)] + [alpha]


def small_world() -> dc.Scenario:
    """24 x 16 cells of 0.5 m: walled in, a wall at column 12 with a gap in rows 11-14 and
    a void (the map's unknown cells) in the top right corner; two robots on the left."""
    states = np.ones((16, 24), dtype=np.uint8)
    states[[0, -1], :] = 2
    states[:, [0, -1]] = 2
    states[0:11, 12] = 2
    states[12:, 20:] = 0
    m = dc.Map.from_array(states, 0.5)
    return dc.Scenario(map=m, robots=[[2.0, 2.0], [3.0, 6.0]], vision_radius=2.0, speed=0.3)


@pytest.fixture(scope="module")
def walled() -> dc.Simulation:
    sim = dc.Simulation(small_world())
    sim.run(max_steps=4)
    return sim


def test_world_rgba_draws_walls_dark_unknown_grey_free_white_frontier_and_outside(
    walled: dc.Simulation,
) -> None:
    snap = plot.snapshot(walled)
    assert snap.outside is not None and snap.outside.sum() == 16  # the 4 x 4 void
    img = plot.world_rgba(snap)
    assert img.shape == (16, 24, 4) and img.dtype == np.uint8
    st = walled.states
    colours = plot.WORLD_COLOURS
    iy, ix = np.argwhere((st == dc.OBSTACLE) & ~snap.outside)[0]  # a wall seen
    assert img[iy, ix].tolist() == _hex(colours["wall"])
    assert st[15, 23] == dc.OBSTACLE and img[15, 23].tolist() == _hex(colours["outside"])
    assert st[14, 16] == 0 and img[14, 16].tolist() == _hex(colours["unknown"])
    iy, ix = np.argwhere(st == dc.FREE)[0]
    assert img[iy, ix].tolist() == _hex(colours["free"])
    iy, ix = np.argwhere(st == 3)[0]
    assert img[iy, ix].tolist() == _hex(colours["frontier"])
    # the truth's walls not yet seen: parts of the ring and of the wall at column 12
    hidden = (st == 0) & (walled.truth == dc.OBSTACLE) & ~snap.outside
    assert hidden[:, 12].any() and hidden.sum() > 20
    faint = plot.world_rgba(snap, truth=True)
    assert (faint[hidden] == _hex(colours["hidden_wall"])).all()
    assert faint[14, 16].tolist() == _hex(colours["unknown"])  # ground stays grey
    same = (st != 0) & (st != 3)
    assert np.array_equal(faint[same], img[same])


def test_cells_are_filled_in_the_robots_colours_from_the_owners(walled: dc.Simulation) -> None:
    owners = walled.paths()["owners"]
    _, ax = plt.subplots()
    plot.plot_map(walled, ax=ax)  # geodesic cells: filled by default
    assert [im.get_gid() for im in ax.images] == ["states", "cells"]
    cells = np.asarray(ax.images[1].get_array())
    st = walled.states
    a_free = round(255 * plot.CELL_ALPHA)
    for robot in (0, 1):
        colour = plot.ROBOT_COLOURS[robot]
        free = (owners == robot) & (st == dc.FREE)
        unknown = (owners == robot) & (st == 0)
        assert free.any() and unknown.any()
        assert (cells[free] == _hex(colour, a_free)).all()
        assert (cells[unknown] == _hex(colour, round(255 * plot.CELL_ALPHA / 2))).all()
    clear = (owners < 0) | (st == dc.OBSTACLE) | (st == 3)
    assert clear.any() and (cells[clear][:, 3] == 0).all()
    assert np.array_equal(
        np.asarray(ax.images[0].get_array()), plot.world_rgba(plot.snapshot(walled))
    )


def test_each_robots_path_runs_to_its_frontier_cell_through_the_first_waypoint(
    walled: dc.Simulation,
) -> None:
    paths = walled.paths()
    _, ax = plt.subplots()
    plot.plot_map(walled, ax=ax)
    drawn = {line.get_gid(): np.asarray(line.get_xydata()) for line in ax.lines if line.get_gid()}
    routes = plot.robot_paths(plot.snapshot(walled))
    assert sorted(drawn) == [f"path {i}" for i, r in enumerate(routes) if r is not None]
    assert drawn, "at least one robot heads for a frontier cell"
    res, (ox, oy) = walled.resolution, walled.origin
    for gid, xy in drawn.items():
        i = int(gid.split()[1])
        np.testing.assert_array_equal(xy[0], walled.positions[i])
        target = xy[-1]
        k = np.flatnonzero((walled.frontier == target).all(axis=1))
        assert len(k) == 1 and walled.frontier_owners[k[0]] == i  # its own frontier cell
        ix, iy = int((target[0] - ox) / res), int((target[1] - oy) / res)
        waypoint = paths["waypoints"][iy, ix]
        if len(xy) == 3:
            np.testing.assert_array_equal(xy[1], waypoint)
        else:
            np.testing.assert_allclose(waypoint, target)  # in sight: robot -> cell


def test_a_rendered_walled_map_has_its_colours_at_the_cells_places(
    walled: dc.Simulation, tmp_path: Path
) -> None:
    from PIL import Image

    fig = plt.figure(figsize=(4.8, 3.2), dpi=100)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    plot.plot_map(walled, ax=ax, cells=False, paths=False, trajectories=False, headings=False)
    ax.set_xlim(0, 12)
    ax.set_ylim(0, 8)
    ax.set_aspect("auto")
    ax.set_axis_off()
    ax.set_title("")
    fig.savefig(tmp_path / "w.png", dpi=100)
    with Image.open(tmp_path / "w.png") as im:
        rgb = np.asarray(im.convert("RGB"))
    assert rgb.shape == (320, 480, 3)  # 20 pixels a cell

    def at(ix: int, iy: int) -> list[int]:
        return rgb[320 - 1 - (20 * iy + 10), 20 * ix + 10].tolist()

    iy, ix = np.argwhere((walled.states == dc.OBSTACLE) & (walled.truth == dc.OBSTACLE))[0]
    assert (iy, ix) != (15, 23) and at(int(ix), int(iy)) == _hex(plot.WORLD_COLOURS["wall"])[:3]
    assert at(22, 14) == [255, 255, 255]  # outside the world
    assert at(16, 14) == _hex(plot.WORLD_COLOURS["unknown"])[:3]
    iy, ix = np.argwhere(walled.states == dc.FREE)[5]
    assert at(int(ix), int(iy)) == [255, 255, 255]
    iy, ix = np.argwhere(walled.states == 3)[0]
    assert at(int(ix), int(iy)) == _hex(plot.WORLD_COLOURS["frontier"])[:3]


def test_convex_runs_keep_their_look_and_fill_cells_only_when_asked(
    fig7_result: dc.RunResult,
) -> None:
    _, ax = plt.subplots()
    plot.plot_map(fig7_result, 10, ax=ax)
    assert len(ax.images) == 1 and not any(line.get_gid() for line in ax.lines)
    sim = dc.Simulation(fig7_result.scenario)
    sim.run(max_steps=10)
    _, ax2 = plt.subplots()
    plot.plot_map(sim, ax=ax2, cells=True, paths=True)
    assert [im.get_gid() for im in ax2.images] == ["states", "cells"]
    cells = np.asarray(ax2.images[1].get_array())
    owners = sim.paths()["owners"]
    free = (sim.states == dc.FREE) & (owners == 3)
    assert free.any() and (cells[free] == _hex(plot.ROBOT_COLOURS[3], 102)).all()
    # convex cells: every path is a straight line, robot -> frontier cell
    routes = [line for line in ax2.lines if line.get_gid()]
    assert routes and all(len(line.get_xydata()) == 2 for line in routes)


def test_missing_paths_and_bad_recorder_options_name_the_parameter(
    walled: dc.Simulation,
) -> None:
    bare = plot.Snapshot.of_simulation(walled, paths=False)
    assert bare.owners is None
    with pytest.raises(dc.InputError, match=r"^cells"):
        plot.plot_map(bare)
    with pytest.raises(dc.InputError, match=r"^paths"):
        plot.plot_map(bare, cells=False)
    plot.plot_map(bare, cells=False, paths=False)  # states and trails need no paths
    with pytest.raises(dc.InputError, match=r"^fps"):
        plot.GifRecorder(walled.scenario, fps=0)
    with pytest.raises(dc.InputError, match=r"^dpi"):
        plot.GifRecorder(walled.scenario, dpi=1.5)  # type: ignore[arg-type]
    with pytest.raises(dc.InputError, match=r"^frames"):
        plot.GifRecorder(walled.scenario).gif()


def test_gif_recorder_draws_a_frame_per_add_in_the_worlds_proportions() -> None:
    from PIL import Image

    scenario = small_world()
    rec = plot.GifRecorder(scenario, dpi=20)
    sim = dc.Simulation(scenario)
    rec.add(sim)
    sim.run(max_steps=2)
    rec.add(sim)
    data = rec.gif()
    assert data[:6] == b"GIF89a" and rec.frames == 2
    with pytest.raises(dc.InputError, match="finished"):
        rec.add(sim)
    import io

    with Image.open(io.BytesIO(data)) as im:
        assert im.n_frames == 2
        # 6 inches wide, 6 * 8 / 12 + 0.6 = 4.6 inches high, at 20 dpi
        assert im.size == (120, 92)


def test_animate_a_walled_run_draws_walls_and_cells_in_every_frame(tmp_path: Path) -> None:
    from PIL import Image

    sim = dc.Simulation(small_world())
    sim.run(max_steps=3)
    assert plot.animate(sim, tmp_path / "w.gif", dpi=20) == 4
    with Image.open(tmp_path / "w.gif") as im:
        assert im.n_frames == 4 and im.size == (120, 92)
        im.seek(3)
        rgb = np.asarray(im.convert("RGB")).reshape(-1, 3)
    wall = _hex(plot.WORLD_COLOURS["wall"])[:3]
    assert (np.abs(rgb.astype(int) - wall).sum(axis=1) < 30).sum() > 20  # the walls are drawn


# --------------------------------------------------------------------------------------------
# Runs with a prior map
# --------------------------------------------------------------------------------------------


def revealed_run() -> dc.RunResult:
    """paper-fig7 with a prior map: two discs at the start, one after iteration 5."""
    sim = dc.Simulation(dc.Scenario.preset("paper-fig7"))
    sim.reveal([[4.0, 4.0], [14.0, 10.0]], 2.0)
    sim.run(max_steps=5)
    sim.reveal([[16.0, 12.0]], 1.5)
    return sim.run()


def test_figures_of_a_run_with_a_prior_map_show_the_run_that_was_made(tmp_path: Path) -> None:
    result = revealed_run()
    at, counts = np.unique(result.revealed_at, return_counts=True)
    assert at.tolist() == [0, 5] and counts.sum() == len(result.revealed_cells) > 0
    for k in (0, 5, 6, 20, result.iterations):
        snap = plot.snapshot(result, k)
        assert snap.explored_fraction == result.explored_fraction[k]
        np.testing.assert_array_equal(snap.positions, result.positions[k])
    plot.plot_map(result, 20)
    assert plot.animate(result, tmp_path / "r.gif", max_frames=4, dpi=20, figsize=(2, 2)) == 4


def test_a_result_pickled_before_reveals_were_recorded_loads_without_them() -> None:
    result = revealed_run()
    rebuild, (state,) = result.__reduce__()
    old = {k: v for k, v in state.items() if k not in ("revealed_cells", "revealed_at")}
    loaded = rebuild(old)
    assert len(loaded.revealed_cells) == 0 and len(loaded.revealed_at) == 0
    assert loaded.revealed_cells.dtype == np.uint32 and loaded.revealed_at.dtype == np.uint64
    # without its reveals the run cannot be made again: a clear error, not another run
    with pytest.raises(dc.InputError, match=r"^iteration: running the result's scenario again"):
        plot.snapshot(loaded, 20)
    plain = dc.Simulation(dc.Scenario.preset("paper-fig7")).run()
    assert len(plain.revealed_cells) == 0


# --------------------------------------------------------------------------------------------
# Figures a reader trusts (issue 14)
# --------------------------------------------------------------------------------------------


def _texts_outside_the_figure(fig: Any) -> list[str]:
    """What a plain savefig (no bbox_inches) cuts off: the drawn texts, labels, legends
    and markers reaching out of the figure, as the texts they hold (or their kind)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    w, h = fig.bbox.width, fig.bbox.height
    out = []
    for ax in fig.axes:
        for artist in ax.get_default_bbox_extra_artists():
            if not artist.get_visible():
                continue
            e = artist.get_window_extent(renderer)
            if e.width == 0 and e.height == 0:
                continue
            if e.x0 < -0.5 or e.y0 < -0.5 or e.x1 > w + 0.5 or e.y1 > h + 0.5:
                text = getattr(artist, "get_text", None)
                out.append(text() if text else type(artist).__name__)
    tight = fig.get_tightbbox(renderer)
    if tight.x0 < -0.01 or tight.y0 < -0.01 or tight.x1 > w / fig.dpi + 0.01:
        out.append(f"tight bbox {tight}")
    return out


def test_coverage_and_objective_keep_their_labels_inside_a_plain_savefig(
    fig7_result: dc.RunResult, fig3: plot.Snapshot
) -> None:
    ax = plot.plot_coverage(fig7_result)
    assert f"100% at {GOLDEN['paper-fig7']['iterations']}" in [t.get_text() for t in ax.texts]
    assert _texts_outside_the_figure(ax.figure) == []
    ax = plot.plot_objective(fig3, theta=0.5)
    assert _texts_outside_the_figure(ax.figure) == []
    ax = plot.plot_map(fig7_result, 10)  # with its legend and colour bar
    assert _texts_outside_the_figure(ax.figure) == []


def test_voronoi_edges_are_drawn_once_and_not_over_the_outline(
    fig7_result: dc.RunResult,
) -> None:
    ax = plot.plot_map(fig7_result, 10)
    (edges,) = [c for c in ax.collections if c.get_gid() == "voronoi"]
    segments = [np.asarray(s) for s in edges.get_segments()]
    keys = {tuple(sorted(map(tuple, np.round(s, 6)))) for s in segments}
    assert len(keys) == len(segments)  # none twice
    snap = plot.snapshot(fig7_result, 10)
    region = np.asarray(fig7_result.scenario.region, dtype=float)
    sides = sum(len(c) for c in snap.cells)
    on_outline = sum(
        plot._on_outline(a, b, region)
        for c in snap.cells
        for a, b in zip(c, np.roll(c, -1, axis=0))
    )
    assert on_outline > 0 and len(segments) == (sides - on_outline) // 2


def _render_map(source: Any, k: int | None = None) -> tuple[np.ndarray, Any]:
    """The map drawn on axes filling a 0.05 m a pixel figure: (rgb, to pixel)."""
    import io

    from PIL import Image

    sc = source if isinstance(source, dc.Scenario) else source.scenario
    region = np.asarray(sc.region, dtype=float)
    lo, hi = region.min(axis=0) - 1.0, region.max(axis=0) + 1.0
    w, h = (hi - lo) / 0.05
    fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    plot.plot_map(
        source,
        k,
        ax=ax,
        voronoi=False,
        density=False,
        trajectories=False,
        headings=False,
        cells=False,
        paths=False,
    )
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("auto")
    ax.set_axis_off()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    with Image.open(buf) as im:
        rgb = np.asarray(im.convert("RGB")).astype(int)

    def pixel(x: float, y: float) -> list[int]:
        col = int((x - lo[0]) / 0.05)
        row = rgb.shape[0] - 1 - int((y - lo[1]) / 0.05)
        return rgb[row, col].tolist()

    return rgb, pixel


def test_the_cell_raster_fills_the_region_outline_and_no_more() -> None:
    scenario = dc.Scenario.preset("paper-fig7")
    region = plot._counter_clockwise(np.asarray(scenario.region, dtype=float))
    _, pixel = _render_map(scenario)
    grey = _hex(plot.STATE_COLOURS[0])[:3]
    checked = 0
    for a, b in zip(region, np.roll(region, -1, axis=0)):
        d = b - a
        if min(abs(d[0]), abs(d[1])) < 1e-9:
            continue  # the slanted sides only
        normal = np.array([d[1], -d[0]]) / np.hypot(*d)  # outward for a CCW polygon
        for t in np.linspace(0.15, 0.85, 8):
            p = a + t * d
            if (scenario.robot_positions - p).__pow__(2).sum(axis=1).min() < 3.0**2:
                continue  # seen at the start: not grey
            inside, outside = p - 0.12 * normal, p + 0.12 * normal
            assert pixel(*inside) == grey, (p, "a white gap inside the outline")
            assert pixel(*outside) == [255, 255, 255], (p, "a grey square outside it")
            checked += 1
    assert checked >= 10


def test_the_map_has_a_key_and_a_density_colour_bar(fig7_result: dc.RunResult) -> None:
    ax = plot.plot_map(fig7_result, 10)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [
        "unknown",
        "explored (free)",
        "frontier",
        "density φ contours",
        "Voronoi cell edges",
        "5 robots, paths",
    ]
    assert len(ax.figure.axes) == 2 and ax.figure.axes[1].get_ylabel() == "density φ"
    _, given = plt.subplots()
    plot.plot_map(fig7_result, 10, ax=given)  # on axes of a caller's: neither, unless asked
    assert given.get_legend() is None and len(given.figure.axes) == 1


def test_twelve_robots_have_twelve_colours() -> None:
    scenario = dc.Scenario.preset("paper-fig7f").random_starts(12, 3, min_separation=1.0)
    sim = dc.Simulation(scenario)
    sim.run(max_steps=3)
    ax = plot.plot_map(sim)
    markers = [
        ln for ln in ax.lines if ln.get_marker() == "o" and ln.get_markerfacecolor() != "none"
    ]
    assert len(markers) == 12
    assert len({matplotlib.colors.to_hex(ln.get_color()) for ln in markers}) == 12
    assert plot.robot_colours(12)[:10] == list(plot.ROBOT_COLOURS)


def test_objective_axis_starts_at_zero_and_a_maximum_at_pi_is_whole(
    fig3: plot.Snapshot,
) -> None:
    ax = plot.plot_objective(fig3, theta=0.5)
    assert ax.get_ylim()[0] == 0.0
    (marks,) = [ln for ln in ax.lines if ln.get_marker() == "v"]
    assert marks.get_clip_on() is False


def test_fig5_legend_sits_beside_its_curves() -> None:
    from discoverage.reproduce import experiments, figures

    fig = figures.fig5_figure(experiments.fig5(experiments.Settings.make(quick=True)))
    fig.canvas.draw()
    (ax_d,) = [a for a in fig.axes if a.get_title().startswith("(d)")]
    legend = ax_d.get_legend().get_window_extent()
    assert legend.x0 >= ax_d.get_window_extent().x1  # outside, on the right: hides nothing
    assert _texts_outside_the_figure(fig) == []
    assert experiments.Settings.make(quick=True).dpi >= 90


def test_scenarios_and_decisions_as_sources(fig3: plot.Snapshot) -> None:
    scenario = dc.Scenario.preset("paper-fig3")
    ax = plot.plot_map(scenario)
    assert "iteration 0" in ax.get_title()
    curve = plot.objective_curve(scenario, theta=0.5)
    np.testing.assert_allclose(curve.top, [-PI / 4, 3 * PI / 4], atol=1e-6)
    plot.plot_objective(scenario)
    with pytest.raises(dc.InputError, match=r"^results: a Scenario has not run"):
        plot.plot_coverage(scenario)  # type: ignore[arg-type]
    with pytest.raises(dc.InputError, match=r"^iteration"):
        plot.plot_map(scenario, 3)
    controller = dc.Controller([[0, 0], [10, 0], [10, 8], [0, 8]])
    occupancy = np.full((40, 50), -1, dtype=np.int8)
    occupancy[15:25, 5:15] = 0
    decision = controller.decide(occupancy, (0.0, 0.0), 0.2, [[2.0, 4.0]], [0.0])
    with pytest.raises(dc.InputError, match=r"^source: a ControlDecision holds no map"):
        plot.plot_map(decision)  # type: ignore[arg-type]
    with pytest.raises(dc.InputError, match=r"^source: a ControlDecision"):
        plot.plot_objective(decision)  # type: ignore[arg-type]


def test_animate_reports_progress_per_frame(tmp_path: Path) -> None:
    sim = dc.Simulation(dc.Scenario.preset("paper-fig6"))
    sim.run(max_steps=3)
    calls: list[tuple[int, int]] = []
    plot.animate(
        sim, tmp_path / "p.gif", dpi=20, figsize=(2, 2), progress=lambda d, t: calls.append((d, t))
    )
    assert calls[-1] == (4, 4) and [d for d, _ in calls][-4:] == [1, 2, 3, 4]

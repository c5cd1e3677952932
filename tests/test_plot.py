"""discoverage.plot: the Fig. 3 maxima, snapshots of a run, the figures and the GIF."""

from __future__ import annotations

import math
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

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
    assert np.array_equal(image, plot.snapshot(fig7_result, 10).states)
    assert ax.collections, "density contours"
    # region outline + 5 Voronoi cells + per robot: path, start marker, current marker
    assert len(ax.lines) == 1 + 5 + 3 * 5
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

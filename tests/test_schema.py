"""One schema: TOML files, dicts, keywords, ``to_dict`` and ``to_toml`` share one definition
of a scenario, its defaults and its errors."""

from __future__ import annotations

import ast
import copy
import json
import math
import re
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

import discoverage as dc

ROOT = Path(__file__).resolve().parents[1]
SQUARE = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]
BASE: dict[str, Any] = {"region": SQUARE, "robots": [{"position": [5.0, 5.0], "heading": 0.0}]}


def toml_value(v: Any) -> str:
    """A JSON-like value as TOML (inline tables for dicts)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


def as_toml(d: dict[str, Any]) -> str:
    return "".join(f"{k} = {toml_value(v)}\n" for k, v in d.items())


def entry_points(d: dict[str, Any]) -> dict[str, Callable[[], dc.Scenario]]:
    """The same document through every way in: TOML text, a dict, keywords, replace."""
    ways: dict[str, Callable[[], dc.Scenario]] = {
        "toml": lambda: dc.Scenario.from_toml_str(as_toml(d)),
        "dict": lambda: dc.Scenario.from_dict(d),
        "json": lambda: dc.Scenario.from_dict(json.loads(json.dumps(d))),
    }
    if "region" in d and "robots" in d:
        rest = {k: v for k, v in d.items() if k not in ("region", "robots")}
        ways["keywords"] = lambda: dc.Scenario(d["region"], d["robots"], **rest)
        base = dc.Scenario(SQUARE, [[5.0, 5.0]])
        ways["replace"] = lambda: base.replace(**d)
    return ways


MISTAKES = [
    ({"thetaa": 1.0}, "thetaa", "unknown field"),
    ({"theta": "a"}, "theta", "expected a number"),
    ({"theta": 0.0}, "theta", "positive"),
    ({"theta": True}, "theta", "expected a number"),
    ({"stay_in_cell": 1}, "stay_in_cell", "expected a boolean"),
    ({"max_iterations": -1}, "max_iterations", "whole number >= 0"),
    ({"neighbourhood": 6}, "neighbourhood", "4 or 8"),
    ({"heading_mode": "best"}, "heading_mode", "best"),
    ({"density": {"kind": "gaussian_mixture", "centres": [[1, 1]]}}, "density.sigma", "required"),
    ({"density": {"kind": "cubic"}}, "density.kind", "unknown variant"),
    ({"density": {"sigma": 1.0}}, "density.kind", "required"),
    ({"density": {"kind": "uniform", "values": [[1.0]]}}, "density.values", "uniform density"),
    ({"density": {"kind": "grid", "values": [[1.0, 2.0], [3.0]]}}, "density.values", "equally"),
    ({"density": [[1.0, 2.0], [3.0, 4.0]]}, "density.values", "shape"),
    ({"robots": [{"position": [5.0, 5.0, 1.0]}]}, "robots.position", "two numbers"),
    ({"robots": [{"position": [5.0, 5.0], "headng": 1.0}]}, "robots.headng", "unknown field"),
    ({"robots": [{"heading": 1.0}]}, "robots.position", "required"),
    ({"robots": [[5.0, 5.0, 1.0]]}, "robots", "shape (n, 2)"),
    ({"robots": [[50.0, 5.0]]}, "robots.position", "outside"),
    ({"robots": [[5.0, 5.0]], "headings": [0.1, 0.2]}, "headings", "2 entries for 1 robots"),
    ({"region": [[0, 0], [1, 0, 2], [0, 1]]}, "region", "shape (k, 2)"),
    ({"resolution": -0.4}, "resolution", "positive"),
    ({"planner": "frontier"}, "planner", "nearest-frontier"),
    ({"planner_params": {"utility": {"betta": 1.0}}}, "planner_params.utility.betta", "unknown"),
    ({"planner_params": {"tree": {}}}, "planner_params.tree", "unknown field"),
    (
        {"planner_params": {"nearest-frontier": {"gain_scale": -1.0}}},
        "planner_params.nearest-frontier.gain_scale",
        ">= 0",
    ),
    (
        {"planner_params": {"random-walk": {"min_hold": 0}}},
        "planner_params.random-walk.min_hold",
        "at least 1",
    ),
]


@pytest.mark.parametrize(("change", "key", "words"), MISTAKES)
def test_one_mistake_raises_one_error_naming_one_key_from_every_entry_point(
    change: dict[str, Any], key: str, words: str
) -> None:
    document = {**BASE, **change}
    for way, make in entry_points(document).items():
        with pytest.raises(dc.ParameterError) as e:
            make()
        assert e.value.parameter == key, way
        assert f"`{key}`" in str(e.value) and words in str(e.value), (way, str(e.value))


def test_a_missing_key_is_the_same_error_from_a_file_and_a_dict() -> None:
    for document in ({"region": SQUARE}, {"robots": [[1.0, 1.0]]}):
        missing = "robots" if "region" in document else "region"
        for way, make in entry_points(document).items():
            with pytest.raises(dc.ParameterError, match="is required") as e:
                make()
            assert e.value.parameter == missing, way


def test_only_text_that_is_not_toml_is_a_scenario_file_error() -> None:
    with pytest.raises(dc.ScenarioFileError) as e:
        dc.Scenario.from_toml_str(as_toml(BASE) + "theta = \n")
    assert e.value.key == "theta"
    with pytest.raises(dc.ScenarioFileError, match="line 1"):
        dc.Scenario.from_toml_str("region = [[0, 0], [1, 0]\n")
    # A key of a table is named by its path, as the schema errors name it.
    with pytest.raises(dc.ScenarioFileError, match=r"`density\.sigma`") as e:
        dc.Scenario.from_toml_str(as_toml(BASE) + '[density]\nkind = "uniform"\nsigma = \n')
    assert e.value.key == "density.sigma"


def schema_keys() -> list[str]:
    """Every key of the schema, in its order, as the schema itself lists them."""
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario.from_dict({"?": 1})
    keys = re.findall(r"`([^`]+)`", str(e.value))[2:]
    return [k for k in keys if k != "neighborhood"]  # the alias of neighbourhood


def test_every_default_has_one_value_whichever_way_the_scenario_came_in() -> None:
    defaults = dc.Scenario.defaults()
    # The keys of walls have no default of their own: a scenario has walls or not, and
    # its sensor, cells and paths follow (docs/maps.md).
    walls = {"map", "obstacles", "sensor", "partition", "paths"}
    # Options written only where they are not the default (overlap off: docs/compare.md;
    # the lattice unshifted: docs/reproduction.md).
    switches = {"record_overlap", "grid_offset", "sensing_rule"}
    assert set(schema_keys()) == set(defaults) | {"region", "robots", "headings"} | walls | switches
    assert defaults == {
        "name": "",
        "resolution": 0.4,
        "vision_radius": 2.0,
        "speed": 0.4,
        "theta": 0.5,
        "sigma": 2.0,
        "heading_mode": "local",
        "neighbourhood": 8,
        "stay_in_cell": True,
        "robot_radius": 0.0,
        "max_iterations": 1000,
        "stall_iterations": 100,
        "planner": "discoverage",
        "planner_params": {
            "nearest-frontier": {
                "potential_scale": 3.0,
                "gain_scale": 1.0,
                "min_frontier_size": 0.75,
                "progress_iterations": 30,
            },
            "utility": {"beta": 0.1},
            "random-walk": {"seed": 0, "min_hold": 5, "max_hold": 20},
        },
        "density": {"kind": "uniform"},
    }
    minimal = {"region": SQUARE, "robots": [[5.0, 5.0]]}
    made = {way: make() for way, make in entry_points(minimal).items()}
    assert all(s == made["toml"] for s in made.values()), made
    s = made["toml"]
    for key, value in defaults.items():
        assert getattr(s, key) == value, key
    assert s.record_overlap is False and s.grid_offset == (0.0, 0.0)
    assert s.sensing_rule == "centre"
    touches = s.replace(sensing_rule="cell_touches")
    assert dc.Scenario.from_toml_str(touches.to_toml()) == touches != s
    with pytest.raises(dc.ParameterError, match="sensing_rule"):
        s.replace(sensing_rule="inside")
    assert "record_overlap" not in s.to_toml()
    on = s.replace(record_overlap=True)
    assert "record_overlap = true" in on.to_toml() and on != s
    assert dc.Scenario.from_toml_str(on.to_toml()) == on
    assert s.to_dict() == {
        **defaults,
        "region": SQUARE,
        "robots": [{"position": [5.0, 5.0], "heading": 0.0}],
    }
    # None stands for "the default" in dicts and keywords.
    assert dc.Scenario(SQUARE, [[5.0, 5.0]], theta=None, density=None, name=None) == s
    # The controller's keywords default to the same values.
    c = dc.Controller(SQUARE)
    assert (c.theta, c.sigma, c.speed, c.heading_mode) == (
        defaults["theta"],
        defaults["sigma"],
        defaults["speed"],
        defaults["heading_mode"],
    )


def test_the_reference_oracle_reads_omitted_keys_as_the_schema_does() -> None:
    from discoverage import reference

    defaults = dc.Scenario.defaults()
    assert reference._DEFAULTS == {k: defaults[k] for k in reference._DEFAULTS}


def plain(value: Any) -> bool:
    """Only dicts, lists, str, int, float, bool (what json writes back as it reads)."""
    if isinstance(value, dict):
        return all(isinstance(k, str) and plain(v) for k, v in value.items())
    if isinstance(value, list):
        return all(plain(v) for v in value)
    return type(value) in (str, int, float, bool)


def scenarios() -> list[dc.Scenario]:
    presets = [dc.Scenario.preset(name) for name, _ in dc.presets()]
    grid = dc.Scenario(SQUARE, [[2.0, 3.0], [7.5, 8.25]], resolution=0.5, headings=[0.25, -3.0])
    values = np.arange(grid.grid_shape[0] * grid.grid_shape[1], dtype=float).reshape(
        grid.grid_shape
    )
    return [
        *presets,
        grid.replace(density=values / 7.0, name="grid", max_iterations=7, neighbourhood=4),
        presets[2].random_starts(12, 5),
    ]


def test_to_dict_is_json_ready_and_reads_back_equal() -> None:
    for s in scenarios():
        d = s.to_dict()
        assert plain(d), s.name
        back = dc.Scenario.from_dict(json.loads(json.dumps(d)))
        assert back == s, s.name
        assert dc.Scenario.from_toml_str(s.to_toml()) == s
        assert dc.Scenario.from_toml_str(s.to_toml()).to_dict() == d
        assert list(d) == [k for k in schema_keys() if k in d], "keys in schema order"


def test_numpy_values_read_as_the_plain_values_they_hold() -> None:
    plain_scenario = dc.Scenario(
        SQUARE, [[2.0, 3.0], [7.0, 8.0]], theta=0.75, neighbourhood=4, stay_in_cell=False
    )
    variants = [
        dict(
            region=np.array(SQUARE, dtype=np.int32),
            robots=np.array([[2, 3], [7, 8]], dtype=np.int64),
            theta=np.float32(0.75),
            neighbourhood=np.int64(4),
            stay_in_cell=np.bool_(False),
        ),
        dict(
            region=np.asfortranarray(SQUARE),
            robots=np.array([[2.0, 9.0, 3.0], [7.0, 9.0, 8.0]])[:, ::2],
            theta=np.array(0.75),
            neighbourhood=4,
            stay_in_cell=False,
            headings=np.zeros(2, dtype=np.float32),
        ),
        dict(
            region=[tuple(c) for c in SQUARE],
            robots=[{"position": np.array([2.0, 3.0])}, {"position": (7, 8), "heading": 0}],
            theta=0.75,
            neighbourhood=4,
            stay_in_cell=False,
        ),
    ]
    for v in variants:
        assert dc.Scenario.from_dict(v) == plain_scenario
        region, robots = v.pop("region"), v.pop("robots")
        assert dc.Scenario(region, robots, **v) == plain_scenario


def test_robots_come_as_tables_or_as_points_with_headings_and_replace_keeps_them_apart() -> None:
    tables = dc.Scenario(SQUARE, [{"position": [2, 2], "heading": 0.5}, {"position": [6, 6]}])
    points = dc.Scenario(SQUARE, np.array([[2, 2], [6, 6]]), headings=[0.5, 0.0])
    assert tables == points
    np.testing.assert_array_equal(tables.robot_headings, [0.5, 0.0])
    # New positions without headings start at the default heading; new tables bring theirs.
    moved = tables.replace(robots=[[3, 3], [7, 7]])
    np.testing.assert_array_equal(moved.robot_headings, [0.0, 0.0])
    np.testing.assert_array_equal(moved.robot_positions, [[3, 3], [7, 7]])
    turned = tables.replace(robots=[{"position": [3, 3], "heading": -1.0}])
    np.testing.assert_array_equal(turned.robot_headings, [-1.0])
    np.testing.assert_array_equal(tables.replace(headings=[1, 2]).robot_headings, [1.0, 2.0])
    # The same forms from a file.
    text = as_toml({"region": SQUARE, "robots": [[2, 2], [6, 6]], "headings": [0.5, 0.0]})
    assert dc.Scenario.from_toml_str(text) == tables


def test_density_comes_as_a_table_a_string_or_grid_rows_from_every_entry_point() -> None:
    base = dc.Scenario(SQUARE, [[5.0, 5.0]], resolution=5.0)
    rows = [[1.0, 2.0], [3.0, 4.0]]
    as_grid = base.replace(density={"kind": "grid", "values": rows})
    for density in (rows, np.array(rows), np.array(rows, dtype=np.int16)):
        assert base.replace(density=density) == as_grid
    assert dc.Scenario.from_toml_str(as_toml({**BASE, "resolution": 5.0, "density": rows})) == (
        dc.Scenario(SQUARE, [[5.0, 5.0]], resolution=5.0, density=rows)
    )
    assert base.replace(density="uniform") == base
    with pytest.raises(dc.ParameterError) as e:
        base.replace(density="cubic")
    assert e.value.parameter == "density"
    np.testing.assert_array_equal(as_grid.density["values"], rows)
    assert as_grid.to_dict()["density"] == {"kind": "grid", "values": rows}
    mixture = {"kind": "gaussian_mixture", "centres": [[1, 1]], "sigma": 2.0}
    assert base.replace(density=mixture).density["scale"] == 1.0


def test_the_stub_offers_every_schema_key_as_a_keyword() -> None:
    tree = ast.parse((ROOT / "python" / "discoverage" / "_core.pyi").read_text())
    scenario = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Scenario")
    keywords: dict[str, list[str]] = {}
    for node in scenario.body:
        if isinstance(node, ast.FunctionDef) and node.name in ("__new__", "replace"):
            keywords.setdefault(node.name, [a.arg for a in node.args.kwonlyargs])
    keys = schema_keys()
    assert set(keywords["__new__"]) == set(keys) - {"region", "robots"}
    assert set(keywords["replace"]) == set(keys)


def test_density_at_gives_phi_as_the_engine_weighs_a_cell_centre() -> None:
    fig7 = dc.Scenario.preset("paper-fig7")
    sim = dc.Simulation(fig7)
    centres = sim.frontier
    phi = fig7.density_at(centres)
    assert phi.shape == (len(centres),) and phi.dtype == np.float64
    means = np.array([[6, 11], [3, 3], [8, 1], [15, 6]], dtype=float)
    d2 = ((centres[:, None, :] - means[None, :, :]) ** 2).sum(axis=2)
    np.testing.assert_allclose(phi, 3.0 * np.exp(-d2 / 18.0).sum(axis=1), rtol=1e-14)
    assert fig7.density_at(np.zeros((0, 2))).shape == (0,)
    np.testing.assert_array_equal(dc.Scenario.preset("paper-fig7f").density_at(centres), 1.0)
    # A grid density: the value of the map cell that holds the point.
    base = dc.Scenario(SQUARE, [[5.0, 5.0]], resolution=2.5)
    values = np.arange(16.0).reshape(4, 4)
    grid = base.replace(density=values)
    ys, xs = np.mgrid[0:4, 0:4]
    cell_centres = np.stack([(xs.ravel() + 0.5) * 2.5, (ys.ravel() + 0.5) * 2.5], axis=1)
    np.testing.assert_array_equal(grid.density_at(cell_centres), values.ravel())
    np.testing.assert_array_equal(grid.density_at([[10.0, 10.0], [0.0, 0.0]]), [15.0, 0.0])
    for bad in ([[10.5, 1.0]], [[math.nan, 1.0]]):
        with pytest.raises(dc.ParameterError) as e:
            grid.density_at(bad)
        assert e.value.parameter == "points"
    with pytest.raises(dc.ParameterError) as e:
        fig7.density_at([1.0, 2.0, 3.0])
    assert e.value.parameter == "points"


def test_controller_reads_its_density_through_the_same_schema() -> None:
    for density, key in [
        ({"kind": "gaussian_mixture", "centres": [[1, 1]]}, "density.sigma"),
        ({"kind": "grid"}, "density.values"),
        ("cubic", "density"),
        ({"kind": "uniform", "scale": 2.0}, "density.scale"),
    ]:
        with pytest.raises(dc.ParameterError) as e:
            dc.Controller(SQUARE, density=density)
        assert e.value.parameter == key
        with pytest.raises(dc.ParameterError) as e:
            dc.Scenario(SQUARE, [[5.0, 5.0]], density=copy.deepcopy(density))
        assert e.value.parameter == key


# --- what users write ----------------------------------------------------------------------


def test_a_closed_ring_and_reversed_corners_are_the_same_region() -> None:
    ccw = dc.Scenario(region=SQUARE, robots=[[5.0, 5.0]])
    ring = dc.Scenario(region=[*SQUARE, SQUARE[0]], robots=[[5.0, 5.0]])
    cw = dc.Scenario(region=SQUARE[::-1], robots=[[5.0, 5.0]])
    assert ring == ccw and cw == ccw and hash(cw) == hash(ccw)
    np.testing.assert_array_equal(ring.region, SQUARE)
    np.testing.assert_array_equal(cw.region, SQUARE[::-1])  # kept as given
    assert dc.Simulation(cw).run() == dc.Simulation(ccw).run()
    fig7 = dc.Scenario.preset("paper-fig7")
    assert fig7.replace(region=fig7.region[::-1]) == fig7


def test_neighborhood_is_read_as_neighbourhood() -> None:
    s = dc.Scenario(region=SQUARE, robots=[[5.0, 5.0]], neighborhood=4)
    assert s.neighbourhood == 4
    assert dc.Scenario.from_toml_str(as_toml(BASE) + "neighborhood = 4\n").neighbourhood == 4


def test_a_top_level_key_after_the_robots_table_says_where_it_belongs() -> None:
    text = as_toml({"region": SQUARE}) + "\n[[robots]]\nposition = [5, 5]\ntheta = 0.6\n"
    with pytest.raises(dc.ParameterError, match=r"before the first \[\[robots\]\]") as e:
        dc.Scenario.from_toml_str(text)
    assert e.value.parameter == "robots.theta"


def test_a_simulation_of_a_preset_by_name() -> None:
    assert dc.Simulation("paper-fig3").scenario == dc.Scenario.preset("paper-fig3")
    with pytest.raises(dc.UnknownPresetError):
        dc.Simulation("paper-fig99")
    with pytest.raises(TypeError, match="Scenario or a preset's name"):
        dc.Simulation(3)  # type: ignore[arg-type]


def test_best_heading_names_its_own_arguments() -> None:
    with pytest.raises(dc.ParameterError) as e:
        dc.best_heading([0, 0], [[1, 1]], [1.0], heading_mode="globl")  # type: ignore[arg-type]
    assert e.value.parameter == "heading_mode"
    with pytest.deprecated_call(), pytest.raises(dc.ParameterError) as e:
        dc.best_heading([0, 0], [[1, 1]], [1.0], mode="globl")  # type: ignore[arg-type]
    assert e.value.parameter == "mode"  # the old name, as the caller wrote it
    with pytest.raises(dc.ParameterError) as e:
        dc.best_heading([0, 0], [[1, 1]], [1.0], previous=float("nan"))
    assert e.value.parameter == "previous"


def test_a_region_listed_from_another_corner_or_clockwise_is_the_same_region() -> None:
    # Clockwise from the same corner is a rotation of the reversed list: equal too.
    ccw = dc.Scenario(region=SQUARE, robots=[[5.0, 5.0]])
    for corners in (np.roll(SQUARE, 1, axis=0), np.roll(SQUARE[::-1], 2, axis=0)):
        other = dc.Scenario(region=corners, robots=[[5.0, 5.0]])
        assert other == ccw and hash(other) == hash(ccw)
    clockwise = [SQUARE[0], SQUARE[3], SQUARE[2], SQUARE[1]]
    assert dc.Scenario(region=clockwise, robots=[[5.0, 5.0]]) == ccw
    assert dc.Scenario(region=[*SQUARE[:3], [0.0, 9.0]], robots=[[5.0, 5.0]]) != ccw
    fig7 = dc.Scenario.preset("paper-fig7")
    shifted = fig7.replace(region=np.roll(fig7.region, 3, axis=0))
    assert shifted == fig7
    # The runs agree with the equality: the same robots, the same trajectories.
    np.testing.assert_array_equal(
        dc.Simulation(shifted).run().positions, dc.Simulation(fig7).run().positions
    )


def test_cell_centres_are_where_a_grid_density_is_given() -> None:
    s = dc.Scenario.preset("paper-fig7")
    centres = s.cell_centres()
    ny, nx = s.grid_shape
    assert centres.shape == (ny, nx, 2)
    sim = dc.Simulation(s)
    ox, oy = sim.origin
    np.testing.assert_allclose(centres[0, 0], [ox + 0.2, oy + 0.2])
    np.testing.assert_allclose(centres[2, 3], [ox + 3.5 * 0.4, oy + 2.5 * 0.4])
    # A grid density built on them is the density it samples.
    values = s.density_at(centres.reshape(-1, 2)).reshape(ny, nx)
    gridded = s.replace(density=values)
    np.testing.assert_allclose(gridded.density_at(centres.reshape(-1, 2)), values.ravel())
    shifted = s.replace(grid_offset=[0.5, 0.0])
    ox, oy = dc.Simulation(shifted).origin  # the lattice moved by half a cell
    np.testing.assert_allclose(shifted.cell_centres()[0, 0], [ox + 0.2, oy + 0.2])
    assert abs(ox - dc.Simulation(s).origin[0]) == pytest.approx(0.2)


def test_a_grid_density_on_another_grid_says_why_it_is_not_resampled() -> None:
    s = dc.Scenario.preset("paper-fig7")
    gridded = s.replace(density=np.ones(s.grid_shape))
    with pytest.raises(dc.ParameterError, match="is not resampled") as e:
        gridded.replace(resolution=0.2)
    assert e.value.parameter == "density.values"
    assert "(38, 50)" in str(e.value) and "cell_centres()" in str(e.value)


def test_toml_mistakes_are_placed_at_file_line_column(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(as_toml(BASE) + 'theta = "0.5"\n', encoding="utf-8")
    line = len(path.read_text(encoding="utf-8").splitlines())
    with pytest.raises(dc.ParameterError) as e:
        dc.Scenario.from_toml(path)
    assert f"({path}:{line}:9)" in str(e.value) and "byte" not in str(e.value)
    assert e.value.parameter == "theta"
    with pytest.raises(dc.ParameterError, match=f"line {line}, column 9"):
        dc.Scenario.from_toml_str(path.read_text(encoding="utf-8"))
    path.write_text(as_toml(BASE) + "theta = \n", encoding="utf-8")
    with pytest.raises(dc.ScenarioFileError, match=f"{path.name}:{line}:"):
        dc.Scenario.from_toml(path)


def test_a_missing_scenario_file_says_so_in_words(tmp_path: Path) -> None:
    with pytest.raises(dc.DiscoverageIOError) as e:
        dc.Scenario.from_toml(tmp_path / "nothing.toml")
    assert str(e.value) == f"{tmp_path / 'nothing.toml'}: no such file"

"""Occupancy maps from Python: `Map`, `maps()`, `map_generators()`, and the `discoverage
maps` / `discoverage map generate|show` commands."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import discoverage as dc
from discoverage import cli

FREE, OBSTACLE, UNKNOWN = dc.FREE, dc.OBSTACLE, dc.UNKNOWN


def png_bytes(pixels: np.ndarray, colour_type: int) -> bytes:
    """A minimal 8-bit PNG (colour type 0 grey, 2 RGB, 4 grey+alpha, 6 RGBA)."""
    height, width = pixels.shape[:2]

    def chunk(kind: bytes, data: bytes) -> bytes:
        return (
            struct.pack(">I", len(data))
            + kind
            + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
        )

    rows = b"".join(b"\x00" + pixels[y].astype(np.uint8).tobytes() for y in range(height))
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(rows))
        + chunk(b"IEND", b"")
    )


# ------------------------------------------------------------------------------------------
# The built-in maps and the generators
# ------------------------------------------------------------------------------------------


def test_maps_lists_the_builtin_maps_with_their_descriptions() -> None:
    names = [name for name, _ in dc.maps()]
    assert names[:6] == ["office-1", "office-2", "cave-1", "cave-2", "maze-1", "obstacles-1"]
    assert {"hall", "hall-full", "campus", "campus-full"} <= set(names)
    assert all(description for _, description in dc.maps())


def test_the_campus_is_the_laser_map_downsampled_twice() -> None:
    campus = dc.Map.builtin("campus")
    assert campus.shape == (1369, 944)
    assert campus.resolution == pytest.approx(0.16, abs=0)
    assert campus.origin == (-10.0, -127.040001)
    assert campus.counts == {"free": 439382, "obstacle": 16702, "unknown": 836252}
    hall = dc.Map.builtin("hall-full")
    assert hall.shape == (650, 700) and hall.resolution == 0.04
    assert hall.counts == {"free": 96346, "obstacle": 4338, "unknown": 354316}


def test_an_unknown_builtin_map_names_the_known_ones() -> None:
    with pytest.raises(dc.ParameterError, match="office-1") as e:
        dc.Map.builtin("atlantis")
    assert e.value.parameter == "name"


def test_generate_is_deterministic_and_takes_the_kinds_parameters() -> None:
    a = dc.Map.generate("office", 1)
    assert a == dc.Map.builtin("office-1")
    assert a.checksum == 0x6EEC3009F8859ED6
    assert a.shape == (150, 200) and a.resolution == 0.2 and a.origin == (0.0, 0.0)
    assert repr(a) == (
        "Map(nx=200, ny=150, resolution=0.2, origin=(0, 0); free 27029, obstacle 2971, unknown 0)"
    )
    small = dc.Map.generate("maze", 3, width=10.0, height=6, corridor_width=1.0)
    assert small.shape == (30, 50)
    assert small != dc.Map.generate("maze", 4, width=10.0, height=6, corridor_width=1.0)
    kinds = {kind: params for kind, _, params in dc.map_generators()}
    assert set(kinds) == {"office", "cave", "maze", "random_obstacles"}
    assert ("density", 0.15) in [(name, default) for name, default, _ in kinds["random_obstacles"]]


@pytest.mark.parametrize(
    ("kwargs", "parameter"),
    [
        ({"colour": 1.0}, "colour"),
        ({"room_size": "big"}, "room_size"),
        ({"room_size": True}, "room_size"),
        ({"resolution": 0.0}, "resolution"),
    ],
)
def test_bad_generator_parameters_name_the_parameter(
    kwargs: dict[str, object], parameter: str
) -> None:
    with pytest.raises(dc.ParameterError) as e:
        dc.Map.generate("office", 1, **kwargs)  # type: ignore[arg-type]
    assert e.value.parameter == parameter


def test_a_bad_kind_or_seed_is_a_parameter_error() -> None:
    with pytest.raises(dc.ParameterError, match="office, cave, maze, random_obstacles"):
        dc.Map.generate("castle")
    with pytest.raises(dc.ParameterError) as e:
        dc.Map.generate("cave", -1)
    assert e.value.parameter == "seed"
    assert dc.Map.generate("cave", 2**64 - 1).counts["free"] > 0
    with pytest.raises(dc.ParameterError, match="integer"):
        dc.Map.generate("cave", 1.5)  # type: ignore[arg-type]


# ------------------------------------------------------------------------------------------
# Arrays and polygons
# ------------------------------------------------------------------------------------------


def test_from_array_takes_states_bools_and_ros_occupancy() -> None:
    states = np.array([[1, 1, 2], [0, 1, 1]], dtype=np.uint8)
    m = dc.Map.from_array(states, 0.5, (2.0, -1.0))
    np.testing.assert_array_equal(m.states, states)
    assert m.origin == (2.0, -1.0) and m.resolution == 0.5 and m.shape == (2, 3)
    walls = dc.Map.from_array(np.array([[False, True]]), 1.0)
    np.testing.assert_array_equal(walls.states, [[FREE, OBSTACLE]])
    ros = dc.Map.from_array(np.array([[-1, 0, 25, 26, 64, 65, 100]], dtype=np.int8), 1.0)
    np.testing.assert_array_equal(
        ros.states, [[UNKNOWN, FREE, FREE, UNKNOWN, UNKNOWN, OBSTACLE, OBSTACLE]]
    )
    strict = dc.Map.from_array(
        np.array([[0, 1, 99, 100]]), 1.0, free_threshold=0, occupied_threshold=100
    )
    np.testing.assert_array_equal(strict.states, [[FREE, UNKNOWN, UNKNOWN, OBSTACLE]])


@pytest.mark.parametrize(
    ("array", "parameter", "words"),
    [
        (np.array([[0, 3]], dtype=np.uint8), "array", "holds 3"),
        (np.array([[0, 101]]), "array", "occupancy 101 at row 0, column 1"),
        (np.array([[0.5]]), "array", "dtype float64"),
        (np.array([1, 1], dtype=np.uint8), "array", "2-D"),
        (np.zeros((0, 3), dtype=np.uint8), "grid", "at least one cell"),
    ],
)
def test_from_array_errors_name_the_array(array: np.ndarray, parameter: str, words: str) -> None:
    with pytest.raises(dc.ParameterError, match=words) as e:
        dc.Map.from_array(array, 1.0)
    assert e.value.parameter == parameter


def test_from_polygon_puts_obstacles_where_their_polygons_hold_cell_centres() -> None:
    region = [[0, 0], [10, 0], [10, 10], [0, 10]]
    box = [[2, 2], [4, 2], [4, 5], [2, 5]]
    ell = [[6, 5], [9, 5], [9, 6], [7, 6], [7, 8], [6, 8]]
    m = dc.Map.from_polygon(region, 1.0, [box, ell])
    assert m.counts == {"free": 89, "obstacle": 11, "unknown": 0}
    assert m.states[3, 2] == OBSTACLE and m.states[6, 7] == FREE
    triangle = dc.Map.from_polygon([[0, 0], [4, 0], [0, 4]], 1.0)
    assert triangle.counts == {"free": 10, "obstacle": 0, "unknown": 6}
    with pytest.raises(dc.RegionError):
        dc.Map.from_polygon([[0, 0], [1, 0]], 1.0)
    with pytest.raises(dc.ParameterError) as e:
        dc.Map.from_polygon(region, 1.0, [box, [[0, 0], [1, 1]]])
    assert e.value.parameter == "obstacles[1]"
    with pytest.raises(dc.ParameterError) as e:
        dc.Map.from_polygon(region, 1.0, 3)  # type: ignore[arg-type]
    assert e.value.parameter == "obstacles"


# ------------------------------------------------------------------------------------------
# Reachability and the world's inputs
# ------------------------------------------------------------------------------------------


def test_reachable_is_a_flood_fill_of_4_or_8_neighbours() -> None:
    # Free top-left 2 x 2 room, a wall, and a cell beyond a diagonal gap (row 0 = bottom).
    states = np.array([[2, 2, 1], [1, 1, 2], [1, 1, 2]], dtype=np.uint8)
    m = dc.Map.from_array(states, 1.0)
    four = m.reachable([[0.5, 2.5]])
    eight = m.reachable([[0.5, 2.5]], connectivity=8)
    assert four.dtype == np.bool_ and four.shape == (3, 3)
    assert four.sum() == 4 and eight.sum() == 5 and eight[0, 2] and not four[0, 2]
    with pytest.raises(dc.ParameterError, match="4 or 8"):
        m.reachable([[0.5, 2.5]], connectivity=6)


def test_a_start_outside_or_in_an_obstacle_names_the_robot() -> None:
    m = dc.Map.builtin("maze-1")
    row, col = np.argwhere(m.states == FREE)[0]
    free = [(col + 0.5) * m.resolution, (row + 0.5) * m.resolution]
    assert m.reachable([free]).sum() == m.counts["free"]
    with pytest.raises(dc.ParameterError, match=r"robot 1 at .* is outside the map") as e:
        m.reachable([free, [-1.0, 3.0]])
    assert e.value.parameter == "starts"
    with pytest.raises(dc.ParameterError, match=r"robot 0 at .* inside an obstacle cell"):
        m.reachable([[0.1, 0.1]])


def test_world_states_give_the_truth_and_a_belief_that_knows_only_the_unknown() -> None:
    hall = dc.Map.builtin("hall")
    truth, belief = hall.world_states([[5.0, 0.0]])
    reached = hall.reachable([[5.0, 0.0]])
    np.testing.assert_array_equal(truth == FREE, reached)
    np.testing.assert_array_equal(truth[~reached], OBSTACLE)
    np.testing.assert_array_equal(belief == OBSTACLE, hall.states == UNKNOWN)
    np.testing.assert_array_equal(belief[hall.states != UNKNOWN], UNKNOWN)
    # Most of the hall's free cells are one room; laser rays through doors stay out.
    assert 0.9 * hall.counts["free"] < reached.sum() < hall.counts["free"]


def test_downsample_keeps_any_obstacle() -> None:
    m = dc.Map.from_array(np.array([[1, 1, 1, 0], [1, 2, 1, 1]], dtype=np.uint8), 0.5)
    coarse = m.downsample(2)
    np.testing.assert_array_equal(coarse.states, [[OBSTACLE, UNKNOWN]])
    assert coarse.resolution == 1.0
    with pytest.raises(dc.ParameterError):
        m.downsample(0)


# ------------------------------------------------------------------------------------------
# Files
# ------------------------------------------------------------------------------------------


def three_states() -> dc.Map:
    k = np.arange(35).reshape(5, 7)
    return dc.Map.from_array(((k * k + k // 3) % 3).astype(np.uint8), 0.05, (-3.25, 7.5))


@pytest.mark.parametrize("image_format", [None, "pgm", "png"])
def test_a_ros_map_written_reads_back_the_same(tmp_path: Path, image_format: str | None) -> None:
    m = three_states()
    m.to_file(tmp_path / "office.yaml", image_format)
    suffix = image_format or "pgm"
    assert (tmp_path / f"office.{suffix}").exists()
    text = (tmp_path / "office.yaml").read_text()
    assert f"image: office.{suffix}\n" in text and "origin: [-3.25, 7.5, 0]" in text
    assert dc.Map.from_file(tmp_path / "office.yaml") == m
    assert not list(tmp_path.glob(".*.tmp"))


def test_an_image_needs_its_resolution_and_reads_with_map_server_rules(tmp_path: Path) -> None:
    m = three_states()
    m.to_file(tmp_path / "alone.png")
    with pytest.raises(dc.ParameterError, match="needs its resolution") as e:
        dc.Map.from_file(tmp_path / "alone.png")
    assert e.value.parameter == "resolution"
    assert dc.Map.from_file(tmp_path / "alone.png", resolution=0.05, origin=(-3.25, 7.5)) == m
    negated = dc.Map.from_file(tmp_path / "alone.png", resolution=0.05, negate=True)
    # Negated, p = v / 255: written free 254 and unknown 205 are both above 0.65.
    np.testing.assert_array_equal(negated.states == OBSTACLE, m.states != OBSTACLE)
    np.testing.assert_array_equal(negated.states == FREE, m.states == OBSTACLE)
    with pytest.raises(dc.ParameterError, match="trinary"):
        dc.Map.from_file(tmp_path / "alone.png", resolution=1.0, mode="fuzzy")  # type: ignore[arg-type]
    with pytest.raises(dc.ParameterError) as e:
        dc.Map.from_file(tmp_path / "alone.png", resolution=1.0, free_thresh=0.9)
    assert e.value.parameter == "free_thresh"


def test_colour_images_are_read_only_when_grey(tmp_path: Path) -> None:
    grey = np.array([[[0, 0, 0], [254, 254, 254]]])
    (tmp_path / "grey.png").write_bytes(png_bytes(grey, 2))
    m = dc.Map.from_file(tmp_path / "grey.png", resolution=1.0)
    np.testing.assert_array_equal(m.states, [[OBSTACLE, FREE]])
    red = np.array([[[0, 0, 0], [255, 0, 0]]])
    (tmp_path / "red.png").write_bytes(png_bytes(red, 2))
    with pytest.raises(dc.ScenarioFileError, match=r"red\.png.*not greyscale") as e:
        dc.Map.from_file(tmp_path / "red.png", resolution=1.0)
    assert e.value.key == "image"
    # Grey + alpha in trinary: map_server averages alpha in, so opaque black reads unknown.
    ga = np.array([[[0, 255], [254, 255]]])
    (tmp_path / "ga.png").write_bytes(png_bytes(ga, 4))
    m = dc.Map.from_file(tmp_path / "ga.png", resolution=1.0)
    np.testing.assert_array_equal(m.states, [[UNKNOWN, FREE]])
    m = dc.Map.from_file(tmp_path / "ga.png", resolution=1.0, mode="scale")
    np.testing.assert_array_equal(m.states, [[OBSTACLE, FREE]])


def test_map_file_errors_name_the_key_the_file_or_the_missing_image(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("image: a.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nscale: 2\n")
    with pytest.raises(dc.ScenarioFileError, match=r"bad\.yaml") as e:
        dc.Map.from_file(bad)
    assert e.value.key == "scale"
    assert isinstance(e.value, ValueError)
    bad.write_text("image: a.pgm\nresolution: 0.1\norigin: [0, 0, 1.57]\n")
    with pytest.raises(dc.ScenarioFileError, match="yaw") as e:
        dc.Map.from_file(bad)
    assert e.value.key == "origin"
    bad.write_text("image: nowhere.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(dc.DiscoverageIOError, match=r"nowhere\.pgm"):
        dc.Map.from_file(bad)
    with pytest.raises(dc.DiscoverageIOError, match=r"absent\.yaml"):
        dc.Map.from_file(tmp_path / "absent.yaml")
    (tmp_path / "junk.png").write_bytes(b"not an image")
    with pytest.raises(dc.ScenarioFileError, match=r"junk\.png"):
        dc.Map.from_file(tmp_path / "junk.png", resolution=1.0)
    with pytest.raises(dc.ParameterError) as e:
        dc.Map.from_file(bad, resolution=0.1)
    assert e.value.parameter == "resolution"


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    head=st.sampled_from([b"", b"P5", b"P2", b"P5 3 2 255\n", b"\x89PNG\r\n\x1a\n", b"image: "]),
    body=st.binary(max_size=200),
    yaml=st.booleans(),
)
def test_any_bytes_as_a_map_file_raise_a_discoverage_error_or_read(
    tmp_path: Path, head: bytes, body: bytes, yaml: bool
) -> None:
    path = tmp_path / ("fuzz.yaml" if yaml else "fuzz.png")
    path.write_bytes(head + body)
    try:
        m = dc.Map.from_file(path) if yaml else dc.Map.from_file(path, resolution=0.1)
    except dc.InternalError:  # a panic caught at the boundary: a bug
        raise
    except dc.DiscoverageError:
        return
    assert m.states.ndim == 2


def test_encode_gives_the_files_a_writer_stages() -> None:
    m = three_states()
    files = m.encode("x.yml", "png")
    assert list(files) == ["x.yml", "x.png"]
    assert files["x.png"].startswith(b"\x89PNG")
    assert files["x.yml"].decode().startswith("image: x.png\nmode: trinary\n")
    assert list(m.encode("only.pgm")) == ["only.pgm"]
    with pytest.raises(dc.ParameterError) as e:
        m.encode("x.bmp")
    assert e.value.parameter == "name"
    with pytest.raises(dc.ParameterError) as e:
        m.encode("x.yaml", "gif")  # type: ignore[arg-type]
    assert e.value.parameter == "image_format"


# ------------------------------------------------------------------------------------------
# The command line
# ------------------------------------------------------------------------------------------


def test_the_maps_command_lists_maps_and_generators(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["maps"]) == 0
    out = capsys.readouterr().out
    for name, description in dc.maps():
        assert name in out and description in out
    assert "office, cave, maze, random_obstacles" in out


def test_map_generate_writes_a_ros_map_and_refuses_to_overwrite(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "office.yaml"
    args = ["map", "generate", "office", "--seed", "1", "--out", str(out)]
    assert cli.main(args) == 0
    printed = capsys.readouterr().out
    assert (
        "200 x 150 cells of 0.2 m (40 x 30 m)" in printed and "office.yaml, office.pgm" in printed
    )
    assert dc.Map.from_file(out) == dc.Map.builtin("office-1")
    before = (tmp_path / "office.pgm").read_bytes()
    assert cli.main([*args[:4], "2", "--out", str(out)]) == 2
    assert "would overwrite" in capsys.readouterr().err
    assert (tmp_path / "office.pgm").read_bytes() == before
    assert cli.main([*args[:4], "2", "--out", str(out), "--force"]) == 0
    assert dc.Map.from_file(out) == dc.Map.generate("office", 2)


def test_map_generate_takes_parameters_and_an_image_format(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "maze.yaml"
    args = ["map", "generate", "maze", "--seed", "3", "--param", "width=10", "--param"]
    assert cli.main([*args, "height=6", "--image-format", "png", "--out", str(out)]) == 0
    m = dc.Map.from_file(out)
    assert m == dc.Map.generate("maze", 3, width=10, height=6)
    assert (tmp_path / "maze.png").read_bytes().startswith(b"\x89PNG")
    assert cli.main([*args, "height=x", "--out", str(tmp_path / "m.yaml")]) == 2
    assert "--param height" in capsys.readouterr().err
    assert cli.main(["map", "generate", "maze", "--param", "depth=2", "--out", str(out)]) == 2
    assert "depth" in capsys.readouterr().err
    assert cli.main(["map", "generate", "maze", "--out", str(tmp_path / "m.txt")]) == 2
    assert ".yaml" in capsys.readouterr().err


def test_map_show_draws_a_builtin_map_or_a_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "maze.png"
    assert cli.main(["map", "show", "maze-1", "--out", str(out)]) == 0
    assert out.read_bytes().startswith(b"\x89PNG")
    assert "maze-1: 120 x 120 cells" in capsys.readouterr().out
    three_states().to_file(tmp_path / "t.yaml")
    assert cli.main(["map", "show", str(tmp_path / "t.yaml"), "--out", str(out)]) == 2
    assert "would overwrite" in capsys.readouterr().err
    assert cli.main(["map", "show", str(tmp_path / "t.yaml"), "--out", str(out), "--force"]) == 0
    missing = str(tmp_path / "missing.yaml")
    assert cli.main(["map", "show", missing, "--out", str(out), "--force"]) == 2
    assert "no such map file" in capsys.readouterr().err
    assert cli.main(["map", "show", "atlantis", "--out", str(tmp_path / "a.png")]) == 2
    assert "office-1" in capsys.readouterr().err


def test_plot_occupancy_draws_free_white_obstacle_black_unknown_grey() -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from discoverage import plot

    m = dc.Map.from_array(np.array([[0, 1, 2]], dtype=np.uint8), 2.0, (1.0, 1.0))
    ax = plot.plot_occupancy(m, title="three")
    image = ax.get_images()[0]
    assert image.get_extent() == [1.0, 7.0, 1.0, 3.0]
    rgba = image.to_rgba(image.get_array())
    assert rgba[0, 1, :3].tolist() == [1.0, 1.0, 1.0]
    assert rgba[0, 2, :3].tolist() == [0.0, 0.0, 0.0]
    assert 0.5 < rgba[0, 0, 0] < 0.7
    assert ax.get_title() == "three"
    plot.figure_png(ax.figure)
    with pytest.raises(dc.InputError):
        plot.plot_occupancy(np.zeros(3))

"""The Python examples in examples/: each runs, small, and writes what it says."""

from __future__ import annotations

import importlib.util
import io
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

pytest.importorskip("matplotlib")
from PIL import Image

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_campus_example_writes_the_figure_and_the_gif_of_a_short_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from discoverage import plot

    campus = load("campus")
    out = tmp_path / "out"
    args = ["--preset", "explore-maze-1", "--iterations", "6", "--frames", "4", "--out", str(out)]
    assert campus.main([*args, "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "explore-maze-1: 6 iterations (max_iterations)" in printed
    assert sorted(p.name for p in out.iterdir()) == ["campus.gif", "campus.png"]
    gif = (out / "campus.gif").read_bytes()
    assert gif[:6] == b"GIF89a" and len(gif) < 300_000
    with Image.open(io.BytesIO(gif)) as im:
        assert im.n_frames == 4  # iterations 0, 2, 4, 6
        assert im.size == (240, 264)  # 6 x 6.6 inches at 40 dpi: the maze is square
    with Image.open(out / "campus.png") as im:
        assert im.format == "PNG"
        w, h = im.size
        rgb = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)
    # 6 x 6.6 inches at 110 dpi, cropped tight: at most the figure and the 0.1 inch pad
    # around it (the map's key beside the axes fills the width)
    assert 500 <= w <= 682 and 500 <= h <= 748
    wall = np.array([int(plot.WORLD_COLOURS["wall"][k : k + 2], 16) for k in (1, 3, 5)])
    assert np.mean(np.abs(rgb - wall).sum(axis=1) < 12) > 0.001  # walls seen are drawn
    # a second run refuses to overwrite them, and leaves them as they were
    assert campus.main([*args, "--quiet"]) == 2
    assert "campus" in capsys.readouterr().err
    assert (out / "campus.gif").read_bytes() == gif


def test_campus_example_refuses_bad_flags_naming_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    campus = load("campus")
    out = str(tmp_path / "o")
    assert campus.main(["--preset", "explore-maze-1", "--frames", "1", "--out", out]) == 2
    assert "--frames" in capsys.readouterr().err
    assert campus.main(["--preset", "no-such-preset", "--out", out]) == 2
    assert "no-such-preset" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        campus.main(["--iterations", "0", "--out", out])
    assert "--iterations" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()

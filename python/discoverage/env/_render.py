"""Rendering shared by the two environments: ``rgb_array`` returns the engine's image of
the belief, ``human`` draws it in one matplotlib window, made at the first call."""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from discoverage.env._engine import Engine, param_error

#: Frames per second of ``human`` rendering (the environments' ``metadata``).
RENDER_FPS = 10


class Rendering:
    """``render`` and ``close`` of an environment with ``engine``, ``render_mode`` and
    ``_figure`` (None until the first ``human`` frame)."""

    engine: Engine
    render_mode: str | None
    _figure: Any

    def render(self) -> npt.NDArray[np.uint8] | None:
        if self.render_mode is None or self.engine.sim is None:
            return None
        image = self.engine.render()
        if self.render_mode == "rgb_array":
            return image
        self._figure = _show(self._figure, image)
        return None

    def close(self) -> None:
        if self._figure is not None:
            import matplotlib.pyplot as plt

            plt.close(self._figure[0])
            self._figure = None


def _show(figure: Any, image: npt.NDArray[np.uint8]) -> Any:
    """Draws `image` in a matplotlib window (``discoverage[plot]``), created at the first
    call; on a backend without windows (Agg) the figure is drawn and not shown."""
    try:
        import matplotlib
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - the test extra has matplotlib
        raise param_error(
            "render_mode", "'human' draws with matplotlib: pip install 'discoverage[plot]'"
        ) from e
    if figure is None:
        fig, ax = plt.subplots()
        ax.set_axis_off()
        artist = ax.imshow(image)
        figure = (fig, artist)
        if matplotlib.get_backend().lower() not in _HEADLESS:
            plt.show(block=False)
    else:
        figure[1].set_data(image)
    figure[0].canvas.draw_idle()
    if matplotlib.get_backend().lower() not in _HEADLESS:
        plt.pause(1.0 / RENDER_FPS)
    return figure


#: Matplotlib backends that draw to files, never to a window.
_HEADLESS = frozenset({"agg", "pdf", "ps", "svg", "cairo", "pgf", "template"})

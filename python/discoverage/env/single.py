"""``discoverage/Explore-v0``: the team as one Gymnasium agent (all robots' headings as
one action), over the same engine as the PettingZoo environment (``docs/env.md``)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from discoverage._core import Scenario
from discoverage.env._engine import Engine, Maps, check_config, param_error
from discoverage.env._render import Rendering
from discoverage.env.parallel import METADATA, observation_space, parallel_env


class ExploreEnv(Rendering, gymnasium.Env[dict[str, Any], Any]):
    """The whole team as one agent: the observation stacks every robot's (a leading axis
    of robots), the action is every robot's heading (``Box(-pi, pi, (n,))``, or with
    ``headings=K`` a ``MultiDiscrete``), the reward the sum of the robots' rewards.
    Keywords: those of ``parallel_env``."""

    metadata: dict[str, Any] = {  # noqa: RUF012 - Gymnasium's instance attribute
        "render_modes": METADATA["render_modes"],
        "render_fps": METADATA["render_fps"],
    }

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode not in (None, *METADATA["render_modes"]):
            raise param_error("render_mode", f"is {render_mode!r}: None, 'human' or 'rgb_array'")
        # The keywords checked as parallel_env checks them (one place for the defaults).
        defaults = parallel_env.__kwdefaults__ or {}
        positional = {"map": None, "robots": 4, "max_cycles": 500}
        unknown = set(kwargs) - set(defaults) - set(positional)
        if unknown:
            raise param_error(
                sorted(unknown)[0], "is not a keyword of discoverage/Explore-v0 (docs/env.md)"
            )
        opts = {**positional, **defaults, **kwargs}
        config = check_config(
            robots=opts["robots"],
            max_cycles=opts["max_cycles"],
            window=opts["window"],
            teammates=opts["teammates"],
            headings=opts["headings"],
            team_share=opts["team_share"],
            step_cost=opts["step_cost"],
            planner=opts["planner"],
            observation_dtype=opts["observation_dtype"],
            starts=opts["starts"],
            min_separation=opts["min_separation"],
            render_scale=opts["render_scale"],
        )
        maps = Maps(opts["map"], opts["map_params"], opts["scenario"], opts["scenario_options"])
        self.engine = Engine(config, maps)
        self.render_mode = render_mode
        n = self.engine.n
        self.observation_space = observation_space(self.engine, n)
        self.action_space: spaces.Space[Any] = (
            spaces.MultiDiscrete([config.headings] * n)
            if config.headings is not None
            else spaces.Box(-math.pi, math.pi, (n,), np.float64)
        )
        self._figure: Any = None

    @property
    def scenario(self) -> Scenario:
        """The current episode's scenario (see ``ExploreParallelEnv.scenario``)."""
        if self.engine.scenario is None:
            raise param_error("scenario", "exists after reset()")
        return self.engine.scenario

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, npt.NDArray[Any]], dict[str, Any]]:
        super().reset(seed=seed)
        if seed is None:
            # Gymnasium's generator, seeded at the last reset(seed=...), draws the episode.
            seed = int(self.np_random.integers(0, 2**63 - 1))
        self.engine.reset(seed)
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._info()

    def step(
        self, action: Any
    ) -> tuple[dict[str, npt.NDArray[Any]], float, bool, bool, dict[str, Any]]:
        if self.engine.sim is None:
            raise param_error("action", "step() comes after reset()")
        if self.engine.ended:
            raise param_error("action", "the episode is over: call reset()")
        # A sequence of planner actions (an exact expert policy) or one array of the space.
        if isinstance(action, (list, tuple)):
            actions = list(action)
        else:
            actions = list(np.asarray(action).reshape(-1))
        self.engine.step(actions)
        reward = float(self.engine.rewards().sum())
        complete = self.engine.complete
        truncated = self.engine.ended and not complete
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, complete, truncated, self._info()

    def _observation(self) -> dict[str, npt.NDArray[Any]]:
        last = self.engine.last
        return {"map": last["maps"], "pose": last["poses"], "teammates": last["teammates"]}

    def _info(self) -> dict[str, Any]:
        return {**self.engine.team_infos(), **self.engine.robot_infos()}

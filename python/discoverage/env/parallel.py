"""``discoverage.env.parallel_env``: a PettingZoo ``ParallelEnv`` over the Rust step.

Agents ``robot_0`` ... ``robot_{n-1}``; each step moves every robot once through the
engine's motion law (``Simulation.apply``). ``docs/env.md`` has the contract.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from pettingzoo import ParallelEnv

from discoverage._core import Scenario
from discoverage.env._engine import Config, Engine, Maps, check_config, param_error
from discoverage.env._render import RENDER_FPS, Rendering

#: The environment's metadata (PettingZoo's keys).
METADATA: dict[str, Any] = {
    "name": "discoverage_explore_v0",
    "render_modes": ["human", "rgb_array"],
    "render_fps": RENDER_FPS,
    "is_parallelizable": True,
}


def parallel_env(
    map: Any = None,
    robots: int = 4,
    max_cycles: int = 500,
    render_mode: str | None = None,
    *,
    map_params: Mapping[str, float] | None = None,
    scenario: Scenario | str | None = None,
    scenario_options: Mapping[str, Any] | None = None,
    starts: str = "random",
    min_separation: float | None = None,
    window: int = 33,
    teammates: int = 3,
    headings: int | None = None,
    team_share: float = 0.0,
    step_cost: float = 0.0,
    planner: str = "discoverage",
    observation_dtype: str = "uint8",
    render_scale: int | None = None,
) -> ExploreParallelEnv:
    """A PettingZoo ``ParallelEnv`` of multi-robot exploration (``docs/env.md``).

    ``map``: None (a convex 20 x 20 m square, 0.4 m cells), a built-in map's name, a
    generator's name (a new map from each episode's seed, with ``map_params``), a ``Map``,
    or a convex region's corners; or ``scenario`` (a ``Scenario`` or a preset's name)
    instead. ``scenario_options``: scenario keys (``vision_radius``, ``speed``,
    ``resolution``, ...). ``robots`` start at random ground cells drawn from the reset seed
    (``starts="scenario"`` keeps a scenario's own). ``headings=K`` makes the action an index
    of K headings instead of a heading. Rewards: each robot's newly explored cells, mixed
    with the team's mean by ``team_share`` (0 own, 1 team), minus ``step_cost``.
    ``planner``: whose motion rules the robots follow (``Simulation(..., planner=)``:
    whether they are held in their cells) and the default expert.
    """
    config = check_config(
        robots=robots,
        max_cycles=max_cycles,
        window=window,
        teammates=teammates,
        headings=headings,
        team_share=team_share,
        step_cost=step_cost,
        planner=planner,
        observation_dtype=observation_dtype,
        starts=starts,
        min_separation=min_separation,
        render_scale=render_scale,
    )
    maps = Maps(map, map_params, scenario, scenario_options)
    return ExploreParallelEnv(config, maps, render_mode)


def observation_space(engine: Engine, robots: int | None = None) -> spaces.Dict:
    """The observation space of one robot, or with `robots` of a team of that many
    (every array with a leading axis of robots)."""
    c = engine.config
    lead = () if robots is None else (robots,)
    w = c.window
    width, height = engine.extent
    far = float(math.hypot(width, height))
    map_dtype: Any = np.float32 if c.float32 else np.uint8
    pose_low = np.broadcast_to(np.array([0.0, 0.0, -math.pi], np.float32), (*lead, 3))
    pose_high = np.broadcast_to(np.array([width, height, math.pi], np.float32), (*lead, 3))
    mate_low = np.broadcast_to(np.array([-far, -far, 0.0], np.float32), (*lead, c.teammates, 3))
    mate_high = np.broadcast_to(np.array([far, far, 1.0], np.float32), (*lead, c.teammates, 3))
    return spaces.Dict(
        {
            "map": spaces.Box(0, 1, (*lead, 5, w, w), map_dtype),
            "pose": spaces.Box(pose_low.copy(), pose_high.copy(), dtype=np.float32),
            "teammates": spaces.Box(mate_low.copy(), mate_high.copy(), dtype=np.float32),
        }
    )


def state_space(engine: Engine) -> spaces.Box:
    """The global belief: the states (ny, nx) uint8 (0 unknown, 1 free, 2 obstacle, 3
    frontier; row 0 the lowest y)."""
    return spaces.Box(0, 3, engine.shape, np.uint8)


class ExploreParallelEnv(Rendering, ParallelEnv[str, dict[str, npt.NDArray[Any]], Any]):  # type: ignore[misc]
    """The environment ``parallel_env`` makes."""

    metadata = METADATA

    def __init__(self, config: Config, maps: Maps, render_mode: str | None = None) -> None:
        if render_mode not in (None, *METADATA["render_modes"]):
            raise param_error("render_mode", f"is {render_mode!r}: None, 'human' or 'rgb_array'")
        self.render_mode = render_mode
        self.engine = Engine(config, maps)
        self.possible_agents = [f"robot_{i}" for i in range(self.engine.n)]
        self.agents: list[str] = []
        obs = observation_space(self.engine)
        act: spaces.Space[Any] = (
            spaces.Discrete(config.headings)
            if config.headings is not None
            else spaces.Box(-math.pi, math.pi, (1,), np.float64)
        )
        # One object per agent, the same at every call (PettingZoo's contract); seeded
        # apart so that sampled actions differ between robots.
        self._observation_spaces = {
            a: obs if i == 0 else _copy(obs) for i, a in enumerate(self.possible_agents)
        }
        self._action_spaces = {
            a: act if i == 0 else _copy(act) for i, a in enumerate(self.possible_agents)
        }
        self.state_space = state_space(self.engine)
        self._figure: Any = None

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space[Any]:
        return self._action_spaces[agent]

    @property
    def scenario(self) -> Scenario:
        """The current episode's scenario (its map and starts): ``Simulation(
        env.scenario, planner=p)`` runs the episode the expert ``p`` drives."""
        if self.engine.scenario is None:
            raise param_error("scenario", "exists after reset()")
        return self.engine.scenario

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, npt.NDArray[Any]]], dict[str, dict[str, Any]]]:
        self.engine.reset(seed)
        self.agents = list(self.possible_agents)
        if self.render_mode == "human":
            self.render()
        return self._observations(), self._infos()

    def step(
        self, actions: Mapping[str, Any]
    ) -> tuple[
        dict[str, dict[str, npt.NDArray[Any]]],
        dict[str, float],
        dict[str, bool],
        dict[str, bool],
        dict[str, dict[str, Any]],
    ]:
        if not self.agents:
            raise param_error("actions", "the episode is over: call reset()")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise param_error("actions", f"has no action for {', '.join(missing)}")
        self.engine.step([actions[a] for a in self.agents])
        rewards = self.engine.rewards()
        complete = self.engine.complete
        over = self.engine.ended
        agents = self.agents
        obs = self._observations()
        infos = self._infos()
        r = dict(zip(agents, rewards.tolist()))
        terminations = {a: complete for a in agents}
        truncations = {a: over and not complete for a in agents}
        if over:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return obs, r, terminations, truncations, infos

    def state(self) -> npt.NDArray[np.uint8]:
        if self.engine.sim is None:
            raise param_error("state", "exists after reset()")
        return self.engine.sim.states

    def _observations(self) -> dict[str, dict[str, npt.NDArray[Any]]]:
        last = self.engine.last
        maps, poses, mates = last["maps"], last["poses"], last["teammates"]
        return {
            a: {"map": maps[i], "pose": poses[i], "teammates": mates[i]}
            for i, a in enumerate(self.possible_agents)
            if a in self.agents
        }

    def _infos(self) -> dict[str, dict[str, Any]]:
        team = self.engine.team_infos()
        robot = self.engine.robot_infos()
        columns = {key: values.tolist() for key, values in robot.items()}
        out: dict[str, dict[str, Any]] = {}
        for i, a in enumerate(self.possible_agents):
            info = dict(team)
            for key, values in columns.items():
                info[key] = values[i]
            out[a] = info
        return out


def _copy(space: spaces.Space[Any]) -> spaces.Space[Any]:
    import copy

    return copy.deepcopy(space)

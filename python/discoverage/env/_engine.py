"""The engine under both environments: one episode of a ``Simulation`` driven by actions.

The PettingZoo ``ParallelEnv`` (``parallel.py``) and the Gymnasium ``Env`` (``single.py``)
are two faces of one ``Engine``: it builds each episode's scenario from a seed, applies the
robots' actions through ``Simulation.apply`` (the engine's motion law), asks Rust for the
observations (``discoverage._core.observe``: windows cropped straight from the belief) and
keeps the rewards and infos. ``docs/env.md`` has the contract.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple, Union, cast

import numpy as np
import numpy.typing as npt

from discoverage import _core
from discoverage._core import Map, Scenario, Simulation
from discoverage.errors import ParameterError

#: The side of the default map, metres: a convex square of 50 x 50 cells of 0.4 m.
DEFAULT_SIDE = 20.0

#: Channels of an observation's local map, in order.
CHANNELS = ("free", "obstacle", "unknown", "frontier", "own")

#: The planners ``policy`` knows (``docs/planners.md``).
PLANNERS = (
    "discoverage",
    "nearest-frontier",
    "utility",
    "voronoi-frontier",
    "lloyd",
    "random-walk",
)


def param_error(name: str, why: str) -> ParameterError:
    """The ``ParameterError`` for parameter `name`, its message starting with the name."""
    return ParameterError(f"{name}: {why}", name)


class Heading(NamedTuple):
    """Drive one step along this heading, radians: a planner's action, accepted by both
    environments whatever their action space (``exact`` expert policies give it)."""

    heading: float


class Target(NamedTuple):
    """Drive toward this point, metres (at most one step, along the partition's path): a
    planner's action, accepted by both environments whatever their action space."""

    x: float
    y: float


#: A planner's action for one robot.
PlannerAction = Union[Heading, Target]


@dataclass(frozen=True)
class Config:
    """The checked options of an environment (``parallel_env``'s keywords)."""

    robots: int
    max_cycles: int
    window: int
    teammates: int
    headings: int | None
    team_share: float
    step_cost: float
    planner: str
    float32: bool
    starts: str
    min_separation: float | None
    render_scale: int | None


def check_config(
    *,
    robots: int,
    max_cycles: int,
    window: int,
    teammates: int,
    headings: int | None,
    team_share: float,
    step_cost: float,
    planner: str,
    observation_dtype: str,
    starts: str,
    min_separation: float | None,
    render_scale: int | None,
) -> Config:
    """The options checked, each mistake a ``ParameterError`` naming its keyword."""

    def whole(name: str, value: Any, low: int, high: int) -> int:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise param_error(name, f"must be a whole number, got {value!r}")
        if not low <= int(value) <= high:
            raise param_error(name, f"must be from {low} to {high}, got {value}")
        return int(value)

    def real(name: str, value: Any, low: float, high: float) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise param_error(name, f"must be a number, got {value!r}")
        v = float(value)
        if not (math.isfinite(v) and low <= v <= high):
            raise param_error(name, f"must be finite, from {low} to {high}, got {value}")
        return v

    if planner not in PLANNERS:
        raise param_error("planner", f"is {planner!r}: one of {', '.join(PLANNERS)}")
    if observation_dtype not in ("uint8", "float32"):
        raise param_error("observation_dtype", f"is {observation_dtype!r}: 'uint8' or 'float32'")
    if starts not in ("random", "scenario"):
        raise param_error("starts", f"is {starts!r}: 'random' or 'scenario'")
    side = whole("window", window, 1, 1025)
    if side % 2 == 0:
        raise param_error("window", f"must be odd (the robot at its centre), got {side}")
    return Config(
        robots=whole("robots", robots, 1, 4096),
        max_cycles=whole("max_cycles", max_cycles, 1, 10**9),
        window=side,
        teammates=whole("teammates", teammates, 0, 1024),
        headings=None if headings is None else whole("headings", headings, 2, 4096),
        team_share=real("team_share", team_share, 0.0, 1.0),
        step_cost=real("step_cost", step_cost, -1e12, 1e12),
        planner=planner,
        float32=observation_dtype == "float32",
        starts=starts,
        min_separation=None
        if min_separation is None
        else real("min_separation", min_separation, 0.0, 1e12),
        render_scale=None if render_scale is None else whole("render_scale", render_scale, 1, 64),
    )


class Maps:
    """Where each episode's map comes from: a fixed scenario, or a generator drawn anew
    from each episode's seed."""

    def __init__(
        self,
        map: Any,
        map_params: Mapping[str, float] | None,
        scenario: Scenario | str | None,
        scenario_options: Mapping[str, Any] | None,
    ) -> None:
        options = dict(scenario_options or {})
        for key in ("robots", "region", "map"):
            if key in options:
                raise param_error(
                    "scenario_options", f"may not hold {key!r}: give it as its own keyword"
                )
        self.kind: str | None = None
        self.params = dict(map_params or {})
        self.options = options
        self.fixed: Scenario | None = None
        if scenario is not None:
            if map is not None:
                raise param_error("map", "give a map or a scenario, not both")
            base = Scenario.preset(scenario) if isinstance(scenario, str) else scenario
            if not isinstance(base, Scenario):
                raise param_error(
                    "scenario", f"must be a Scenario or a preset's name, not {type(scenario)}"
                )
            self.fixed = base.replace(**options) if options else base
        elif isinstance(map, str) and map in _generators():
            self.kind = map
            Map.generate(map, 0, **self.params)  # the parameters checked now
        else:
            if self.params:
                raise param_error("map_params", "go with a generator's name as the map")
            self.fixed = _fixed_scenario(map, options)

    def scenario(self, seed: int) -> Scenario:
        """The map of the episode of `seed`, with one robot at an anchor of its ground."""
        if self.fixed is not None:
            return self.fixed
        assert self.kind is not None
        generated = Map.generate(self.kind, seed, **self.params)
        return _sized(
            Scenario(map=generated, robots=[_anchor(generated)], **self.options), self.options
        )


def _fixed_scenario(map: Any, options: dict[str, Any]) -> Scenario:
    if map is None:
        s = DEFAULT_SIDE
        region: Any = [[0.0, 0.0], [s, 0.0], [s, s], [0.0, s]]
        return Scenario(region=region, robots=[[s / 2, s / 2]], **options)
    if isinstance(map, str):
        builtin = [name for name, _ in _core.maps()]
        if map not in builtin:
            raise param_error(
                "map",
                f"is {map!r}: a built-in map ({', '.join(builtin)}), a generator "
                f"({', '.join(_generators())}), a Map, or a convex region's corners",
            )
        preset = f"explore-{map}"
        if preset in [name for name, _ in _core.presets()]:
            anchor = Scenario.preset(preset).to_dict()["robots"][0]["position"]
        else:
            anchor = _anchor(Map.builtin(map))
        return _sized(Scenario(map=map, robots=[anchor], **options), options)
    if isinstance(map, Map):
        return _sized(Scenario(map=map, robots=[_anchor(map)], **options), options)
    try:
        corners = np.asarray(map, dtype=np.float64)
    except (TypeError, ValueError):
        corners = np.zeros((0,))
    if corners.ndim != 2 or corners.shape[1] != 2 or corners.shape[0] < 3:
        raise param_error(
            "map",
            "must be a built-in map's or a generator's name, a Map, or a convex region's "
            f"corners (k, 2); got {type(map).__name__}",
        )
    return Scenario(region=corners, robots=[corners.mean(axis=0)], **options)


def _sized(s: Scenario, options: Mapping[str, Any]) -> Scenario:
    """A scenario on a map with the robots of the presets on maps: a fifth of a cell in
    radius where the options leave ``robot_radius`` at its default (point robots slide
    along wall faces and never see the wall cells beside them; docs/algorithm.md section
    13)."""
    if "robot_radius" not in options:
        return s.replace(robot_radius=s.resolution / 5)
    return s


def _generators() -> list[str]:
    return [kind for kind, _, _ in _core.map_generators()]


def _anchor(m: Map) -> list[float]:
    """The centre of the free cell nearest the map's middle: the start from which a
    generated map's ground (one connected component) is reached."""
    states = m.states
    free = np.argwhere(states == 1)
    if len(free) == 0:
        raise param_error("map", "has no free cell to start from")
    mid = (np.array(states.shape, dtype=np.float64) - 1) / 2
    iy, ix = free[int(np.argmin(((free - mid) ** 2).sum(axis=1)))]
    ox, oy = m.origin
    r = m.resolution
    return [ox + (ix + 0.5) * r, oy + (iy + 0.5) * r]


class Engine:
    """One environment's episodes."""

    def __init__(self, config: Config, maps: Maps) -> None:
        self.config = config
        self.maps = maps
        self.rng = np.random.default_rng()
        self.sim: Simulation | None = None
        self.scenario: Scenario | None = None
        self.experts: dict[str, _core.Expert] = {}
        # The grid of every episode (a generator's size depends on its parameters only).
        probe = self._episode_scenario(0)
        self.n = config.robots if config.starts == "random" else len(probe.to_dict()["robots"])
        sim = Simulation(probe)
        self.shape: tuple[int, int] = sim.states.shape
        self.origin = sim.origin
        self.resolution = sim.resolution
        self.extent = (self.shape[1] * self.resolution, self.shape[0] * self.resolution)
        self.cycle = 0
        self.path_length = np.zeros(self.n)
        self.last: dict[str, Any] = {}

    def _episode_scenario(self, seed: int) -> Scenario:
        c = self.config
        base = self.maps.scenario(seed)
        if c.starts == "random":
            base = base.random_starts(c.robots, seed, c.min_separation)
        changes: dict[str, Any] = {
            # The environment ends the episode at max_cycles; the engine must not first.
            "max_iterations": max(c.max_cycles + 1, base.to_dict()["max_iterations"]),
            "stall_iterations": c.max_cycles + 1,
        }
        if "planner_params" not in self.maps.options:
            changes["planner_params"] = {"random-walk": {"seed": seed}}
        return base.replace(**changes)

    def reset(self, seed: int | None) -> None:
        """A new episode: `seed` fixes it whole (map, starts); None continues the
        generator of the last seed given (fresh entropy before any)."""
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise param_error("seed", f"must be a whole number >= 0 or None, got {seed!r}")
            self.rng = np.random.default_rng(int(seed))
            episode = int(seed)
        else:
            episode = int(self.rng.integers(0, 2**63 - 1))
        self.scenario = self._episode_scenario(episode)
        self.sim = Simulation(self.scenario, planner=cast(Any, self.config.planner))
        self.experts = {}
        self.cycle = 0
        self.path_length = np.zeros(self.n)
        self.last = self._observe()

    def _observe(self) -> dict[str, Any]:
        assert self.sim is not None
        c = self.config
        return _core.observe(self.sim, c.window, c.teammates, c.float32)

    def step(self, actions: Sequence[Any]) -> None:
        """One cycle with one action per robot (see ``actions_to_apply``)."""
        assert self.sim is not None
        headings, targets, to_target = self.actions_to_apply(actions)
        before = self.last["positions"]
        if to_target.any():
            self.sim.apply(headings=headings, targets=targets, to_target=to_target)
        else:
            self.sim.apply(headings=headings)
        self.cycle += 1
        self.last = self._observe()
        self.path_length += np.hypot(*(self.last["positions"] - before).T)

    def actions_to_apply(
        self, actions: Sequence[Any]
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """The arguments of ``Simulation.apply`` for one action per robot: a ``Heading``
        or a ``Target`` (a planner's), else an element of the action space (a heading in
        (-pi, pi], shape (1,) or a number; with ``headings=K``, the index k of heading
        2 pi k / K)."""
        n = self.n
        if len(actions) != n:
            raise param_error("actions", f"has {len(actions)} entries for {n} robots")
        targets = np.zeros((n, 2))
        to_target = np.zeros(n, dtype=bool)
        k = self.config.headings
        if k is None and all(type(a) is np.ndarray and a.shape == (1,) for a in actions):
            # The common case, a learner's headings: one array, checked at once.
            headings = np.concatenate(actions).astype(np.float64, copy=False)
            if np.isfinite(headings).all():
                return headings, targets, to_target
        headings = np.zeros(n)
        for i, a in enumerate(actions):
            if isinstance(a, Target):
                targets[i] = (float(a.x), float(a.y))
                to_target[i] = True
                continue
            if isinstance(a, Heading):
                headings[i] = float(a.heading)
                continue
            if k is not None:
                v = np.asarray(a)
                if v.shape not in ((), (1,)) or v.dtype.kind not in "iu":
                    raise param_error(
                        "actions", f"robot {i}'s action must be an index 0..{k - 1}, got {a!r}"
                    )
                idx = int(v.reshape(()))
                if not 0 <= idx < k:
                    raise param_error(
                        "actions", f"robot {i}'s action {idx} is not an index 0..{k - 1}"
                    )
                headings[i] = discrete_heading(idx, k)
                continue
            try:
                v = np.asarray(a, dtype=np.float64)
            except (TypeError, ValueError):
                v = np.zeros((2,))
            if v.shape not in ((), (1,)) or not math.isfinite(float(v.reshape(-1)[0])):
                raise param_error(
                    "actions", f"robot {i}'s action must be a finite heading, got {a!r}"
                )
            headings[i] = float(v.reshape(()))
        return headings, targets, to_target

    def expert(self, name: str) -> dict[str, Any]:
        """What planner `name` decides for the current state (one call per cycle)."""
        assert self.sim is not None and self.scenario is not None
        if name not in PLANNERS:
            raise param_error("name", f"is {name!r}: one of {', '.join(PLANNERS)}")
        e = self.experts.get(name)
        if e is None:
            e = self.experts[name] = _core.Expert(self.scenario, cast(Any, name))
        return e.decide(self.sim)

    @property
    def complete(self) -> bool:
        assert self.sim is not None
        return self.sim.end_reason == "complete"

    @property
    def ended(self) -> bool:
        """Whether the episode is over: complete, at max_cycles, or the engine stopped."""
        assert self.sim is not None
        return self.sim.end_reason is not None or self.cycle >= self.config.max_cycles

    def rewards(self) -> npt.NDArray[np.float64]:
        """Each robot's reward for the last cycle: its newly explored cells, mixed with the
        team's mean by `team_share`, minus the step cost (0 before the first cycle)."""
        if self.cycle == 0:
            return np.zeros(self.n)
        own: npt.NDArray[np.float64] = self.last["newly_explored"].astype(np.float64)
        w = self.config.team_share
        if w == 0.0:
            return own - self.config.step_cost
        return np.asarray((1.0 - w) * own + w * own.mean() - self.config.step_cost, np.float64)

    def team_infos(self) -> dict[str, Any]:
        """The team's figures of the current state (more keys may come: a dict)."""
        assert self.sim is not None
        return {
            "explored_fraction": float(self.last["explored_fraction"]),
            "iteration": self.cycle,
            # The compare metrics of the last cycle (docs/compare.md).
            "unemployed_robots": int(self.last["unemployed_robots"]),
            "wall_contacts": int(self.last["wall_contacts"]),
            "robot_contacts": int(self.last["robot_contacts"]),
        }

    def robot_infos(self) -> dict[str, npt.NDArray[Any]]:
        """Per-robot figures, each an array (n,): the cells each newly explored in the
        last cycle and the path each drove so far, metres."""
        return {
            "newly_explored": self.last["newly_explored"],
            "path_length": self.path_length.copy(),
        }

    def render(self) -> npt.NDArray[np.uint8]:
        """The belief as an RGB image (rows top = highest y), robots as coloured squares."""
        assert self.sim is not None
        states = self.sim.states
        ny, nx = states.shape
        scale = self.config.render_scale or max(1, math.ceil(256 / max(nx, ny)))
        img = _PALETTE[np.minimum(states, 3)]
        img = np.repeat(np.repeat(img, scale, axis=0), scale, axis=1)
        half = max(1, scale)
        for i, (x, y) in enumerate(self.last["positions"]):
            cx = int((x - self.origin[0]) / self.resolution * scale)
            cy = int((y - self.origin[1]) / self.resolution * scale)
            img[max(0, cy - half) : cy + half + 1, max(0, cx - half) : cx + half + 1] = (
                _ROBOT_COLOURS[i % len(_ROBOT_COLOURS)]
            )
        return np.ascontiguousarray(img[::-1])


def discrete_heading(k: int, count: int) -> float:
    """Heading k of `count` evenly spaced ones, radians in (-pi, pi]: 2 pi k / count."""
    h = 2.0 * math.pi * k / count
    return h - 2.0 * math.pi if h > math.pi else h


#: Colours of the states unknown, free, obstacle, frontier.
_PALETTE = np.array([[200, 200, 200], [255, 255, 255], [38, 38, 38], [230, 85, 13]], np.uint8)
_ROBOT_COLOURS = np.array(
    [[31, 119, 180], [44, 160, 44], [214, 39, 40], [148, 103, 189], [140, 86, 75]], np.uint8
)

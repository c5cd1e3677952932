"""Policies for the environments: the built-in planners as experts, and a random policy.

``policy("discoverage")(env)`` is the action each robot of `env` would take under the
DisCoverage planner in the current state, decided by the engine's own planner (Rust,
``discoverage._core.Expert``) on the simulation's view, nothing moved. ``exact=True`` (the
default) gives the planner's actions themselves (``Heading`` / ``Target``: both
environments take them whatever their action space), so that an episode driven by the
policy is the run of ``Simulation(env.scenario, planner=name)`` bit for bit; ``exact=False``
gives them in the environment's action space (the heading of each robot's move, or the
nearest of K headings): labels for imitation learning.
"""

from __future__ import annotations

import math
from typing import Any, Union

import numpy as np

from discoverage.env._engine import PLANNERS, Engine, Heading, PlannerAction, Target, param_error
from discoverage.env.parallel import ExploreParallelEnv
from discoverage.env.single import ExploreEnv

#: An environment of this package.
AnyEnv = Union[ExploreParallelEnv, ExploreEnv]


class Policy:
    """A callable: ``policy(env)`` gives the actions for `env`'s current state, a dict of
    agent to action for the PettingZoo environment, a list (exact) or an array (in the
    action space) for the Gymnasium one."""

    def __init__(self, name: str, *, exact: bool = True, seed: int | None = None) -> None:
        if name != "random" and name not in PLANNERS:
            raise param_error("name", f"is {name!r}: 'random' or a planner ({', '.join(PLANNERS)})")
        if name == "random" and exact:
            exact = False  # a random heading is an action of the space already
        self.name = name
        self.exact = exact
        self._rng = np.random.default_rng(seed)

    def __repr__(self) -> str:
        return f"Policy({self.name!r}, exact={self.exact})"

    def __call__(self, env: AnyEnv) -> Any:
        engine = _engine_of(env)
        if engine.sim is None:
            raise param_error("env", "has no episode yet: call reset() first")
        actions = self._team(engine)
        if isinstance(env, ExploreParallelEnv):
            return {a: actions[i] for i, a in enumerate(env.possible_agents) if a in env.agents}
        if self.exact:
            return actions
        if engine.config.headings is not None:
            return np.array(actions, dtype=np.int64)
        return np.array([float(np.asarray(a).reshape(())) for a in actions])

    def _team(self, engine: Engine) -> list[Any]:
        """One action per robot."""
        n = engine.n
        k = engine.config.headings
        if self.name == "random":
            if k is not None:
                return [np.int64(v) for v in self._rng.integers(0, k, n)]
            return [np.array([h]) for h in self._rng.uniform(-math.pi, math.pi, n)]
        d = engine.expert(self.name)
        if self.exact:
            return [
                Target(float(t[0]), float(t[1])) if go else Heading(float(h))
                for h, t, go in zip(d["headings"], d["targets"], d["to_target"])
            ]
        moves = d["move_headings"]
        if k is not None:
            return [np.int64(nearest_heading(float(h), k)) for h in moves]
        return [np.array([float(h)]) for h in moves]


def policy(name: str, *, exact: bool = True, seed: int | None = None) -> Policy:
    """The policy `name`: a built-in planner ("discoverage", "nearest-frontier",
    "utility", "voronoi-frontier", "lloyd", "random-walk") as an expert, or "random"
    (uniform headings from `seed`). See the module's text for `exact`. An expert is
    asked once per step: a planner with state of its own (random-walk) draws anew at each
    call."""
    return Policy(name, exact=exact, seed=seed)


def nearest_heading(heading: float, count: int) -> int:
    """The index k of the heading 2 pi k / `count` nearest `heading` (radians)."""
    return round(heading / (2.0 * math.pi / count)) % count


def _engine_of(env: Any) -> Engine:
    inner = getattr(env, "unwrapped", env)
    engine = getattr(inner, "engine", None)
    if not isinstance(engine, Engine):
        raise param_error(
            "env", f"must be an environment of discoverage.env, not {type(env).__name__}"
        )
    return engine


__all__ = ["Heading", "PlannerAction", "Policy", "Target", "nearest_heading", "policy"]

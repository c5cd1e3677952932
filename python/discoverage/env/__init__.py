"""Learning environments over the Rust step (``discoverage[env]``, ``docs/env.md``).

- ``parallel_env(...)``: a PettingZoo ``ParallelEnv``, one agent per robot;
- ``discoverage/Explore-v0`` (``ExploreEnv``): the team as one Gymnasium agent, registered
  when this module is imported (``gymnasium.make("discoverage.env:discoverage/Explore-v0")``
  imports it);
- ``policy(name)``: the built-in planners as expert policies, and a random one.

>>> from discoverage.env import parallel_env, policy
>>> env = parallel_env(robots=2, max_cycles=5)
>>> observations, infos = env.reset(seed=1)
>>> observations["robot_0"]["map"].shape
(5, 33, 33)
>>> _ = env.step(policy("discoverage")(env))
"""

from __future__ import annotations

try:
    import gymnasium
    import pettingzoo  # noqa: F401
except ImportError as e:  # pragma: no cover - the test extra installs both
    raise ImportError(
        "discoverage.env needs gymnasium and pettingzoo: pip install 'discoverage[env]'"
    ) from e

from discoverage.env._engine import CHANNELS, Heading, PlannerAction, Target, discrete_heading
from discoverage.env.parallel import ExploreParallelEnv, parallel_env
from discoverage.env.policies import Policy, nearest_heading, policy
from discoverage.env.single import ExploreEnv

#: The Gymnasium id of ``ExploreEnv``.
ENV_ID = "discoverage/Explore-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="discoverage.env.single:ExploreEnv")

__all__ = [
    "CHANNELS",
    "ENV_ID",
    "ExploreEnv",
    "ExploreParallelEnv",
    "Heading",
    "PlannerAction",
    "Policy",
    "Target",
    "discrete_heading",
    "nearest_heading",
    "parallel_env",
    "policy",
]

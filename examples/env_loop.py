"""The learning loop of discoverage.env, with nothing to train: a random policy and the
DisCoverage expert over 10 seeded episodes each, their mean return and T90.

    pip install 'discoverage[env]'
    python examples/env_loop.py            # about ten seconds

Every episode is fixed by its seed (the robots' starts; on a generated map the map too),
so both policies meet the same ten episodes. The return is the team's: the sum over robots
of the cells each newly explored, minus a step cost per robot and step. T90 is the first
step at which 90 % of the ground is explored (None when the episode ended before).
"""

from __future__ import annotations

import statistics
from typing import Any

from discoverage.env import parallel_env, policy

EPISODES = 10
STEP_COST = 0.1


def episode(env: Any, act: Any, seed: int) -> tuple[float, int | None]:
    """One episode of `act` from `seed`: the team's return and T90."""
    env.reset(seed=seed)
    total, t90 = 0.0, None
    while env.agents:
        _, rewards, _, _, infos = env.step(act(env))
        total += sum(rewards.values())
        if t90 is None and infos["robot_0"]["explored_fraction"] >= 0.9:
            t90 = infos["robot_0"]["iteration"]
    return total, t90


def main() -> None:
    env = parallel_env(robots=4, max_cycles=300, step_cost=STEP_COST)
    for name in ("random", "discoverage"):
        act = policy(name, seed=0)
        runs = [episode(env, act, seed) for seed in range(EPISODES)]
        returns = [r for r, _ in runs]
        t90s = [t for _, t in runs if t is not None]
        t90 = f"{statistics.mean(t90s):.1f}" if t90s else "never"
        print(
            f"{name:12s} mean return {statistics.mean(returns):8.1f}   "
            f"mean T90 {t90} ({len(t90s)} of {EPISODES} episodes reached 90 %)"
        )


if __name__ == "__main__":
    main()

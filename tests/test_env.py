"""The learning environments (discoverage.env, docs/env.md): PettingZoo and Gymnasium over
the Rust step, the expert policies, and the observations built in Rust."""

from __future__ import annotations

import math
import sys
from typing import Any

import pytest

if sys.version_info < (3, 10):  # pragma: no cover - the env extra needs Python 3.10
    pytest.skip("gymnasium 1.x and pettingzoo need Python 3.10", allow_module_level=True)

import gymnasium
import numpy as np
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test, render_test
from pettingzoo.utils import parallel_to_aec

import discoverage as dc
from discoverage.env import (
    ENV_ID,
    ExploreEnv,
    Heading,
    Target,
    discrete_heading,
    nearest_heading,
    parallel_env,
    policy,
)

#: A small generated office (60 x 50 cells of 0.2 m): walls, geodesic cells, line of sight.
OFFICE = {"map": "office", "map_params": {"width": 12.0, "height": 10.0, "room_size": 4.0}}


def small(**kwargs: Any) -> Any:
    return parallel_env(robots=3, max_cycles=40, window=11, **kwargs)


def test_parallel_api_test_passes_continuous_and_discrete() -> None:
    parallel_api_test(small(), num_cycles=30)
    parallel_api_test(small(headings=8), num_cycles=30)
    parallel_api_test(small(**OFFICE), num_cycles=30)


def test_parallel_seed_test_passes_on_a_generated_map() -> None:
    parallel_seed_test(lambda: small(**OFFICE), num_cycles=30)


def test_render_test_passes_for_human_and_rgb_array() -> None:
    render_test(lambda render_mode=None: parallel_to_aec(small(render_mode=render_mode)))


# The action is a heading in (-pi, pi] (the contract), not Gymnasium's suggested
# [-1, 1]: check_env recommends, it does not fail.
@pytest.mark.filterwarnings("ignore:.*symmetric and normalized space:UserWarning")
def test_gymnasium_check_env_passes_and_the_id_is_registered() -> None:
    # Made by id, so that check_env can try the other render modes from the spec.
    for kwargs in ({"robots": 3}, {"robots": 2, "headings": 6, **OFFICE}):
        made = gymnasium.make(ENV_ID, max_cycles=30, window=11, render_mode="rgb_array", **kwargs)
        check_env(made.unwrapped, skip_render_check=False)
        made.close()
    env = gymnasium.make(ENV_ID, robots=2, max_cycles=10, window=9)
    obs, _ = env.reset(seed=4)
    assert obs["map"].shape == (2, 5, 9, 9)
    assert obs["pose"].shape == (2, 3) and obs["teammates"].shape == (2, 3, 3)
    assert isinstance(env.unwrapped, ExploreEnv)
    env.close()
    # The module prefix imports discoverage.env (and so registers the id) first.
    again = gymnasium.make(f"discoverage.env:{ENV_ID}", robots=2, max_cycles=10, window=9)
    assert np.array_equal(again.reset(seed=4)[0]["map"], obs["map"])


def test_observation_and_action_spaces_are_the_same_object_per_agent() -> None:
    env = small()
    for a in env.possible_agents:
        assert env.observation_space(a) is env.observation_space(a)
        assert env.action_space(a) is env.action_space(a)
    assert env.observation_space("robot_0") is not env.observation_space("robot_1")
    box = env.action_space("robot_0")
    assert box.shape == (1,) and box.low[0] == -math.pi and box.high[0] == math.pi


def trajectory(env: Any, name: str, seed: int) -> list[np.ndarray]:
    """The positions after each step of an episode driven by the expert `name`."""
    env.reset(seed=seed)
    expert = policy(name)
    out = []
    while env.agents:
        env.step(expert(env))
        out.append(env.engine.sim.positions.copy())
    return out


@pytest.mark.parametrize(
    "name",
    ["discoverage", "nearest-frontier", "utility", "voronoi-frontier", "lloyd", "random-walk"],
)
def test_expert_episode_is_the_simulation_of_that_planner_bit_for_bit(name: str) -> None:
    for kwargs, seed in (({}, 3), (OFFICE, 5)):
        env = parallel_env(robots=3, max_cycles=60, window=9, planner=name, **kwargs)
        steps = trajectory(env, name, seed)
        sim = dc.Simulation(env.scenario, planner=name)
        assert len(steps) >= 10, "the episode ran"
        for k, positions in enumerate(steps):
            sim.step()
            assert np.array_equal(sim.positions, positions), f"{name} {kwargs}: step {k}"
        # The episode's end is the simulation's: complete, or both still running.
        assert (sim.end_reason == "complete") == env.engine.complete


def test_discoverage_policy_explores_a_convex_map_to_the_end() -> None:
    env = parallel_env(robots=4, max_cycles=400, window=9)
    env.reset(seed=1)
    expert = policy("discoverage")
    while env.agents:
        _, _, terminations, truncations, infos = env.step(expert(env))
    assert all(terminations.values()) and not any(truncations.values())
    assert infos["robot_0"]["explored_fraction"] == 1.0
    assert env.agents == []
    with pytest.raises(dc.ParameterError, match="reset"):
        env.step({})


def test_truncation_at_max_cycles() -> None:
    env = parallel_env(robots=2, max_cycles=7, window=9)
    env.reset(seed=0)
    for k in range(7):
        _, _, term, trunc, infos = env.step({a: np.array([0.5]) for a in env.agents})
        assert infos["robot_1"]["iteration"] == k + 1
        assert infos["robot_0"]["wall_contacts"] == infos["robot_0"]["robot_contacts"] == 0
        assert 0 <= infos["robot_0"]["unemployed_robots"] <= 2
    assert trunc == {"robot_0": True, "robot_1": True}
    assert term == {"robot_0": False, "robot_1": False}
    assert env.agents == []


def test_reset_seed_fixes_starts_and_generated_map() -> None:
    env, other = small(**OFFICE), small(**OFFICE)
    env.reset(seed=11)
    other.reset(seed=11)
    assert env.scenario == other.scenario
    assert np.array_equal(env.engine.sim.truth, other.engine.sim.truth)
    other.reset(seed=12)
    assert not np.array_equal(env.engine.sim.truth, other.engine.sim.truth), "a new map"
    assert not np.array_equal(env.engine.sim.positions, other.engine.sim.positions)
    # reset() without a seed continues from the last seed: the same sequence again.
    env.reset(seed=11)
    env.reset()
    other.reset(seed=11)
    other.reset()
    assert env.scenario == other.scenario


def oracle_window(
    states: np.ndarray, owners: np.ndarray, p: np.ndarray, i: int, w: int, origin: Any, res: float
) -> np.ndarray:
    """The window of robot i at p computed in numpy from the whole grid."""
    ny, nx = states.shape
    cx = math.floor((p[0] - origin[0]) / res)
    cy = math.floor((p[1] - origin[1]) / res)
    out = np.zeros((5, w, w), np.uint8)
    h = w // 2
    for r in range(w):
        for c in range(w):
            iy, ix = cy - h + r, cx - h + c
            if not (0 <= ix < nx and 0 <= iy < ny):
                out[1, r, c] = 1
                continue
            s = states[iy, ix]
            out[0, r, c] = s == dc.FREE
            out[1, r, c] = s == dc.OBSTACLE
            out[2, r, c] = s in (dc.UNKNOWN, dc.FRONTIER)
            out[3, r, c] = s == dc.FRONTIER
            out[4, r, c] = s != dc.OBSTACLE and owners[iy, ix] == i
    return out


def test_windows_are_the_crop_of_the_belief_with_own_cells() -> None:
    for kwargs in ({}, OFFICE):
        env = parallel_env(robots=4, max_cycles=50, window=15, **kwargs)
        obs, _ = env.reset(seed=2)
        expert = policy("discoverage")
        for _ in range(12):
            obs, *_ = env.step(expert(env))
        sim = env.engine.sim
        states = sim.states
        owners = sim.paths()["owners"].reshape(states.shape)
        # Robots near the border see beyond the grid: obstacle there.
        for i, p in enumerate(sim.positions):
            want = oracle_window(states, owners, p, i, 15, sim.origin, sim.resolution)
            got = obs[f"robot_{i}"]["map"]
            assert np.array_equal(got, want), f"robot {i} {kwargs}"
        assert obs["robot_0"]["map"][4].sum() > 0, "the robot owns cells around it"


def test_pose_and_teammates() -> None:
    env = parallel_env(robots=3, max_cycles=10, teammates=4, window=9)
    obs, _ = env.reset(seed=5)
    sim = env.engine.sim
    p, h = sim.positions, sim.headings
    o = sim.origin
    for i in range(3):
        pose = obs[f"robot_{i}"]["pose"]
        assert pose.dtype == np.float32
        assert np.allclose(pose, [p[i, 0] - o[0], p[i, 1] - o[1], h[i]], atol=1e-5)
        mates = obs[f"robot_{i}"]["teammates"]
        others = sorted((j for j in range(3) if j != i), key=lambda j: np.hypot(*(p[j] - p[i])))
        assert np.allclose(mates[:2, :2], p[others] - p[i], atol=1e-5)
        assert mates[:2, 2].tolist() == [1.0, 1.0]
        assert mates[2:].tolist() == [[0.0, 0.0, 0.0]] * 2, "padding beyond the team"


def test_float32_observations_equal_the_bytes() -> None:
    a = parallel_env(robots=2, max_cycles=5, window=9)
    b = parallel_env(robots=2, max_cycles=5, window=9, observation_dtype="float32")
    oa, _ = a.reset(seed=3)
    ob, _ = b.reset(seed=3)
    assert ob["robot_1"]["map"].dtype == np.float32
    assert np.array_equal(oa["robot_1"]["map"].astype(np.float32), ob["robot_1"]["map"])
    assert b.observation_space("robot_1").contains(ob["robot_1"])


def test_rewards_own_team_share_and_step_cost() -> None:
    own = parallel_env(robots=3, max_cycles=20, window=9, step_cost=0.5)
    team = parallel_env(robots=3, max_cycles=20, window=9, team_share=1.0)
    own.reset(seed=8)
    team.reset(seed=8)
    expert = policy("discoverage")
    for _ in range(10):
        _, ro, *_ = own.step(expert(own))
        _, rt, *_ = team.step(expert(team))
        newly = own.engine.sim.result().newly_explored_by_robot[-1]
        assert [ro[f"robot_{i}"] for i in range(3)] == [float(v) - 0.5 for v in newly]
        assert len(set(rt.values())) == 1
        assert rt["robot_0"] == pytest.approx(float(newly.sum()) / 3)


def test_infos_hold_explored_fraction_newly_explored_and_path_length() -> None:
    env = small(**OFFICE)
    env.reset(seed=4)
    expert = policy("nearest-frontier")
    for _ in range(15):
        _, _, _, _, infos = env.step(expert(env))
    result = env.engine.sim.result()
    lengths = np.hypot(*np.diff(result.positions, axis=0).transpose(2, 0, 1)).sum(axis=0)
    assert lengths.max() > 1.0
    for i in range(3):
        info = infos[f"robot_{i}"]
        assert info["explored_fraction"] == result.explored_fraction[-1]
        assert info["newly_explored"] == result.newly_explored_by_robot[-1][i]
        assert info["path_length"] == pytest.approx(lengths[i], rel=1e-12)


def test_state_is_the_global_belief_and_render_an_rgb_image() -> None:
    env = small(render_mode="rgb_array")
    env.reset(seed=1)
    state = env.state()
    assert env.state_space.contains(state)
    assert np.array_equal(state, env.engine.sim.states)
    image = env.render()
    assert image is not None and image.dtype == np.uint8 and image.ndim == 3
    ny, nx = state.shape
    assert image.shape[2] == 3 and image.shape[0] % ny == 0 and image.shape[1] % nx == 0
    # The top-left pixel is the highest row's first cell: an unknown cell is grey.
    assert state[-1, 0] == dc.UNKNOWN and image[0, 0].tolist() == [200, 200, 200]


def test_discrete_headings_and_inexact_policies_stay_in_the_space() -> None:
    assert [discrete_heading(k, 4) for k in range(4)] == [0.0, math.pi / 2, math.pi, -math.pi / 2]
    assert nearest_heading(-math.pi / 2 + 0.1, 4) == 3 and nearest_heading(3.1, 4) == 2
    env = small(headings=8, **OFFICE)
    env.reset(seed=6)
    labels = policy("discoverage", exact=False)
    for _ in range(5):
        actions = labels(env)
        for a, v in actions.items():
            assert env.action_space(a).contains(v)
        env.step(actions)
    cont = small()
    cont.reset(seed=6)
    exact = policy("discoverage")(cont)
    approx = policy("discoverage", exact=False)(cont)
    for a in cont.agents:
        assert isinstance(exact[a], (Heading, Target))
        assert cont.action_space(a).contains(approx[a])
        if isinstance(exact[a], Heading):
            assert approx[a][0] == exact[a].heading


def test_gymnasium_env_expert_gives_the_simulation_run() -> None:
    env = ExploreEnv(robots=3, max_cycles=50, window=9, **OFFICE)
    env.reset(seed=9)
    expert = policy("discoverage")
    sim = dc.Simulation(env.scenario, planner="discoverage")
    total = 0.0
    for _ in range(30):
        _, reward, _, _, info = env.step(expert(env))
        sim.step()
        total += reward
        assert np.array_equal(sim.positions, env.engine.sim.positions)
    assert total == float(sim.result().newly_explored[1:31].sum())
    assert info["path_length"].shape == (3,)


def test_bad_input_is_a_parameter_error_naming_it() -> None:
    for kwargs, name in (
        ({"window": 10}, "window"),
        ({"robots": 0}, "robots"),
        ({"planner": "astar"}, "planner"),
        ({"map": "nowhere"}, "map"),
        ({"map": [[0, 0], [1, 1]]}, "map"),
        ({"map_params": {"width": 10}}, "map_params"),
        ({"team_share": 2.0}, "team_share"),
        ({"observation_dtype": "int16"}, "observation_dtype"),
        ({"render_mode": "ansi"}, "render_mode"),
    ):
        with pytest.raises(dc.ParameterError) as e:
            parallel_env(**kwargs)
        assert e.value.parameter == name, kwargs
    env = small(headings=4)
    env.reset(seed=0)
    for bad in (4, 1.5, np.array([0, 1])):
        with pytest.raises(dc.ParameterError, match="robot 0"):
            env.step({a: bad if a == "robot_0" else 0 for a in env.agents})
    cont = small()
    cont.reset(seed=0)
    with pytest.raises(dc.ParameterError, match="robot 1"):
        cont.step({"robot_0": 0.0, "robot_1": float("nan"), "robot_2": 0.0})
    with pytest.raises(dc.ParameterError, match="robot_2"):
        cont.step({"robot_0": 0.0, "robot_1": 0.0})
    with pytest.raises(dc.ParameterError, match="seed"):
        cont.reset(seed=-1)
    with pytest.raises(dc.ParameterError, match="name"):
        policy("astar")
    # Nothing moved by the refused steps.
    assert cont.engine.cycle == 0 and env.engine.cycle == 0


def test_example_loop_discoverage_beats_random_on_the_same_episode() -> None:
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "examples" / "env_loop.py"
    spec = importlib.util.spec_from_file_location("example_env_loop", path)
    assert spec is not None and spec.loader is not None
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    env = parallel_env(robots=4, max_cycles=300, step_cost=example.STEP_COST)
    expert_return, expert_t90 = example.episode(env, policy("discoverage"), 0)
    random_return, _ = example.episode(env, policy("random", seed=0), 0)
    assert expert_t90 is not None and expert_t90 < 300
    assert expert_return > random_return


def test_bench_env_section_measures_each_case_on_one_thread() -> None:
    from discoverage import bench

    settings = bench.Settings(
        env_grids=(32,),
        env_grid=32,
        env_team_sizes=(3,),
        env_steps=4,
        env_budget_ms=1000,
        env_repeats=2,
    )
    out = bench.bench_env(settings)
    assert out["threads"] == 1
    cases = {(c["map"], c["robots"]): c for c in out["cases"]}
    assert set(cases) == {("convex", 8), ("office", 8), ("convex", 3), ("office-known-free", 8)}
    for c in out["cases"]:
        assert c["steps"] == 4 and len(c["raw_step_s"]) == 2
        assert c["robot_steps_per_s"] == pytest.approx(c["robots"] / c["step_s"])
        assert c["apply_observe_s"] > 0 and c["apply_s"] > 0
    assert cases[("office", 8)]["partition"] == "geodesic"
    assert cases[("office-known-free", 8)]["paths"] == "known-free"
    table = "\n".join(bench._render_env(out))
    assert "robot-steps/s" in table and "office-known-free (geodesic, known-free)" in table


def test_a_preset_with_its_own_starts_is_the_presets_run() -> None:
    env = parallel_env(scenario="explore-maze-1", starts="scenario", max_cycles=80, window=9)
    assert env.possible_agents == [f"robot_{i}" for i in range(4)]
    steps = trajectory(env, "discoverage", seed=0)
    sim = dc.Simulation(dc.Scenario.preset("explore-maze-1"))
    assert len(steps) == 80
    for k, positions in enumerate(steps):
        sim.step()
        assert np.array_equal(sim.positions, positions), f"step {k}"
    fraction = env.engine.team_infos()["explored_fraction"]
    assert fraction == sim.result().explored_fraction[-1] and fraction > 0.1


def test_robots_on_maps_have_the_presets_radius_unless_the_options_set_one() -> None:
    """As in the presets on maps: a fifth of a cell (point robots stall at wall faces);
    convex regions keep the paper's point robots, an explicit radius is kept."""

    def radius(**keywords: Any) -> float:
        env = parallel_env(robots=2, max_cycles=3, **keywords)
        env.reset(seed=1)
        return float(env.engine.sim.scenario.robot_radius)

    assert radius(map="maze-1") == 0.04
    assert radius(map="office", map_params={"width": 16, "height": 12}) == 0.04
    assert radius(map="hall") == 0.016
    assert radius(map=None) == 0.0
    assert radius(map="maze-1", scenario_options={"robot_radius": 0.0}) == 0.0

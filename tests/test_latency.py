"""Latency in the loop: the executor's timeline (which chunk index runs on which step, what is
held mid-step), zero latency equal to no latency, the env's mid-step switch, and evaluate runs
that are deterministic and record the latency."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from toy_env import TOY_ID

from crossformer_bench.evaluation.runner import RunConfigMismatch, parse_latency
from crossformer_bench.policies.base import ChunkExecutor, Policy
from crossformer_bench.policies.latency import MEASURED, LatencyExecutor

DT = 0.1  # a control step of 100 ms


class Clock(Policy):
    """Answers the observation ``{"t": step}`` with a chunk whose action ``i`` is
    ``[100 * step + i]``: every executed action says which query and index it came from."""

    name = "clock"

    def __init__(self, horizon: int = 4):
        self.action_space = spaces.Box(-1e6, 1e6, (1,), np.float64)
        self.horizon, self.queries = horizon, []

    def reset(self, task, seed=None):
        self.queries = []

    def act(self, obs):
        self.queries.append(obs["t"])
        return np.array([[100.0 * obs["t"] + i] for i in range(self.horizon)])


def _run(executor, steps=12):
    actions, held = [], []
    executor.reset({}, seed=0)
    for t in range(steps):
        actions.append(float(executor({"t": t})[0]))
        h = executor.held()
        held.append(None if h is None else (float(h[0][0]), h[1]))
    return actions, held, executor.policy.queries


@pytest.mark.parametrize("mode, execute", [("receding", None), ("receding", 2), ("ensemble", None)])
def test_zero_latency_runs_exactly_as_the_plain_executor(mode, execute):
    plain = _run(ChunkExecutor(Clock(), mode=mode, execute=execute))
    zero = _run(LatencyExecutor(Clock(), 0.0, DT, 10, mode=mode, execute=execute))
    assert zero[0] == plain[0] and zero[2] == plain[2] and set(zero[1]) == {None}


def test_whole_steps_of_latency_drop_the_passed_actions_and_overlap_the_next_query():
    # 200 ms = 2 steps, chunks of 4: a query leaves 2 actions to run while the next computes.
    actions, held, queries = _run(LatencyExecutor(Clock(), 200.0, DT, 10))
    assert queries == [0, 2, 4, 6, 8, 10]
    # The first query is free (the world waits for the first command); then a query made on
    # step q answers at q + 2 with its actions 2 and 3 for steps q + 2 and q + 3.
    assert actions[:4] == [0, 1, 2, 3]
    assert actions[4:8] == [202, 203, 402, 403]
    assert set(held) == {None}


def test_a_latency_inside_a_step_holds_the_old_action_for_its_share_of_the_substeps():
    # 150 ms = 1.5 steps: the answer lands halfway through step q + 1, whose first 5 of 10
    # substeps still run the previous action.
    actions, held, queries = _run(LatencyExecutor(Clock(), 150.0, DT, 10))
    assert queries[:3] == [0, 3, 6]
    assert actions[:7] == [0, 1, 2, 3, 301, 302, 303]
    assert held[4] == (3.0, 5) and held[7] == (303.0, 5)
    assert held[5] is None and held[6] is None


def test_a_chunk_shorter_than_the_latency_idles_and_runs_its_freshest_action():
    idle = LatencyExecutor(Clock(horizon=1), 300.0, DT, 10, idle=lambda last: last * 0 - 1)
    actions, _, queries = _run(idle, steps=8)
    assert queries == [0, 1, 4, 7]  # one query in flight at a time
    assert actions == [0, -1, -1, -1, 100, -1, -1, 400]  # the env's idle command between
    actions, _, _ = _run(LatencyExecutor(Clock(horizon=1), 300.0, DT, 10), steps=8)
    assert actions == [0, 0, 0, 0, 100, 100, 100, 400]  # by default the last command holds


def test_ensemble_averages_only_what_has_arrived():
    ex = LatencyExecutor(Clock(), 150.0, DT, 10, mode="ensemble", ensemble_k=0.0)
    actions, held, queries = _run(ex, steps=5)
    assert queries == [0, 1, 3]  # asked, answered 1.5 steps later, asked again
    assert actions == pytest.approx([0, 1, (2 + 101) / 2, (3 + 102) / 2, (103 + 301) / 2])
    assert held[2] == (2.0, 5) and held[4] == (103.0, 5)


def test_measured_latency_takes_the_calls_seconds_and_bad_values_are_refused():
    ex = LatencyExecutor(Clock(), MEASURED, DT, 10)
    ex.reset({}, seed=0)
    ex.push(ex.policy.act({"t": 0}), seconds=0.0)  # the first: free
    out = [float(ex.next_action()[0])]
    for _ in range(3):
        assert not ex.needs_query()  # the last call took no time: query once the queue is out
        out.append(float(ex.next_action()[0]))
    assert out == [0, 1, 2, 3] and ex.needs_query()
    ex.push(ex.policy.act({"t": 4}), seconds=0.25)
    assert ex.latencies_ms == pytest.approx([0.0, 250.0])
    with pytest.raises(RuntimeError, match="in flight"):
        ex.push(ex.policy.act({"t": 4}), seconds=0.25)
    with pytest.raises(ValueError, match="needs push"):
        LatencyExecutor(Clock(), MEASURED, DT).push(np.zeros((4, 1)))
    for bad in (-1.0, float("nan"), "fast"):
        with pytest.raises(ValueError, match="latency_ms"):
            LatencyExecutor(Clock(), bad, DT)
    assert parse_latency("50") == "50" and parse_latency("0") is None
    assert parse_latency("12.50") == "12.5" and parse_latency(MEASURED) == MEASURED
    with pytest.raises(ValueError, match="milliseconds"):
        parse_latency("-3")


def test_the_env_switches_to_the_new_action_mid_step_and_says_how_it_idles():
    from crossformer_bench.registration import register_envs

    register_envs()
    env = gym.make("CrossFormer/ALOHA-Uncap-v0", image_size=32)
    u = env.unwrapped
    home = u.home_action()
    other = home.copy()
    other[:6] += 0.3
    runs = []
    for hold in (None, (home, u.n_substeps // 2), (other, u.n_substeps // 2)):
        env.reset(seed=3)
        if hold is not None:
            u.hold_action(*hold)
        runs.append(env.step(other)[0]["proprio_bimanual"])
    np.testing.assert_array_equal(runs[0], runs[2])  # joint targets: holding the same is a no-op
    assert not np.array_equal(runs[0], runs[1])  # half a step still at home shows
    assert u.idle_action(other) is other  # joint targets: the last one holds
    with pytest.raises(ValueError, match="substeps must be in"):
        u.hold_action(home, u.n_substeps)
    env.close()
    arm = gym.make("CrossFormer/WidowX-CarrotOnPlate-v0", image_size=32).unwrapped
    last = arm.action_space.high.astype(np.float32)
    idle = arm.idle_action(last)
    assert not idle[:6].any() and (idle[6:] == last[6:]).all()  # deltas: stand still
    arm.close()


def test_evaluate_with_latency_is_deterministic_recorded_and_not_pooled(run_toy, tmp_path):
    plain = run_toy("scripted", protocol="extended", trials=4)
    slow = [
        run_toy("scripted", protocol="extended", trials=4, latency="250", out=tmp_path / d)
        for d in ("a", "b")
    ]
    assert [e["steps"] for e in slow[0]] == [e["steps"] for e in slow[1]]
    # One episode ends on its first (free) command: no delayed query to average.
    assert [e["latency_ms"] for e in slow[0]] == [250.0, 250.0, 250.0, None]
    assert sum(e["steps"] for e in slow[0]) > sum(e["steps"] for e in plain)
    assert json.loads((tmp_path / "a" / "run.json").read_text())["latency"] == "250"
    assert "latency_ms" not in plain[0]
    with pytest.raises(RunConfigMismatch, match="latency"):
        run_toy("scripted", protocol="extended", trials=4, latency="100", out=tmp_path / "a")
    assert all(e["env_id"] == TOY_ID for e in plain)

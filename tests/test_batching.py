"""Batched policy inference across envs: ``act_batch`` (one model forward for K envs, each with
its own state), the executor's query/push/next_action split, and ``envs_per_worker`` giving the
records of one env at a time."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from toy_env import TOY_SPEC
from typer.testing import CliRunner

from crossformer_bench.cli import app
from crossformer_bench.data.generate import GenerateConfig, generate
from crossformer_bench.evaluation import RunConfig, evaluate, runner
from crossformer_bench.evaluation.protocol import get_protocol
from crossformer_bench.evaluation.runner import EPISODES_FILE, group_jobs, plan
from crossformer_bench.policies import ChunkExecutor, Policy, PolicyUnavailable
from crossformer_bench.policies.base import act_batch
from crossformer_bench.policies.crossformer.policy import CrossFormerPolicy
from crossformer_bench.spec import ENVS
from crossformer_bench.training import train

CARROT = "CrossFormer/WidowX-CarrotOnPlate-v0"
SPOON = "CrossFormer/WidowX-SpoonOnCloth-v0"


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory, tiny_train_config):
    """A tiny CrossFormer trained for 10 steps on 4 generated WidowX episodes at 16 px."""
    root = tmp_path_factory.mktemp("data")
    generate(GenerateConfig("widowx_sim", 4, image_size=16), root / "widowx_sim")
    out = tmp_path_factory.mktemp("run") / "tiny"
    train(tiny_train_config(out, root))
    return str(out / "best")


def _strip(episodes):
    return [{k: v for k, v in e.items() if k != "wall_s"} for e in episodes]


def _lines(out):
    return [json.loads(line) for line in (out / EPISODES_FILE).read_text().splitlines()]


class _Counting(Policy):
    """Chunk [[t, t], [t+1, t+1], [t+2, t+2]] * 0.1 + the observation's ``x``; t counts calls."""

    name = "counting"

    def __init__(self, env=None, horizon=3):
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.horizon, self.calls = horizon, 0

    def reset(self, task, seed=None):
        self.calls = 0

    def act(self, observation):
        base = self.calls
        self.calls += 1
        chunk = 0.1 * np.repeat(np.arange(base, base + self.horizon)[:, None], 2, axis=1)
        return chunk + observation.get("x", 0.0)


# -- (a) envs_per_worker gives the records of one env at a time ------------------------------


def test_scripted_records_are_the_same_with_three_envs_per_worker(tmp_path):
    specs = [ENVS[CARROT], ENVS[SPOON]]
    cfg = RunConfig("scripted", "paper", trials=3, image_size=16)
    one = evaluate(specs, cfg, tmp_path / "one")
    three = evaluate(specs, cfg, tmp_path / "three", envs_per_worker=3)
    assert [(e["env_id"], e["seed"]) for e in three] == [(s.id, i) for s in specs for i in range(3)]
    assert _strip(three) == _strip(one)
    assert sorted(map(json.dumps, _strip(_lines(tmp_path / "three")))) == sorted(
        map(json.dumps, _strip(one))
    )


def test_groups_resume_and_go_through_the_worker_backend(monkeypatch, tmp_path):
    cfg = RunConfig("random", "paper", trials=7, image_size=8)
    one = evaluate([TOY_SPEC], cfg, tmp_path / "one")
    units = []

    def serial(fn, jobs, workers, backend="process", address=None):  # a pool without processes
        for job in jobs:
            units.append([j.seed for j in job])
            yield fn(job)

    monkeypatch.setattr(runner, "run_jobs", serial)
    out = tmp_path / "three"
    three = evaluate([TOY_SPEC], cfg, out, workers=2, envs_per_worker=3)
    assert units == [[0, 1, 2], [3, 4], [5, 6]]
    assert _strip(three) == _strip(one)
    kept = [e for e in _lines(out) if e["seed"] not in (1, 4, 5)]
    (out / EPISODES_FILE).write_text("".join(json.dumps(e) + "\n" for e in kept))
    units.clear()
    again = evaluate([TOY_SPEC], cfg, out, workers=2, envs_per_worker=2)
    assert units == [[1, 4], [5]] and [e["seed"] for e in _lines(out)][-3:] == [1, 4, 5]
    assert _strip(again) == _strip(one)


def test_a_policy_gone_mid_episode_fails_that_episode_alone_and_groups_record(
    monkeypatch, tmp_path
):
    make = runner.make_policy

    def flaky(name, env, **kwargs):  # seed 1's policy stops answering at its third call
        policy = make(name, env, **kwargs)
        reset, act = policy.reset, policy.act

        def on_reset(task, seed=None):
            policy.seed, policy.calls = seed, 0
            reset(task, seed=seed)

        def on_act(observation):
            policy.calls += 1
            if policy.seed == 1 and policy.calls == 3:
                raise PolicyUnavailable("the server went away")
            return act(observation)

        policy.reset, policy.act = on_reset, on_act
        return policy

    monkeypatch.setattr(runner, "make_policy", flaky)
    cfg = RunConfig("scripted", "paper", trials=3, image_size=8)
    one = evaluate([TOY_SPEC], cfg, tmp_path / "one")
    rec = tmp_path / "rrd"
    three = evaluate([TOY_SPEC], cfg, tmp_path / "three", envs_per_worker=3, record=rec)
    assert _strip(three) == _strip(one)
    assert three[1]["error"] == "the server went away" and three[1]["steps"] == 2
    assert [e.get("error") for e in three[::2]] == [None, None] and three[0]["success"]
    name = TOY_SPEC.id.split("/")[-1]
    assert sorted(p.name for p in rec.iterdir()) == [f"{name}_seed{s}.rrd" for s in range(3)]


def test_group_jobs_cuts_each_env_into_groups_of_k():
    specs = [ENVS[CARROT], ENVS[SPOON]]
    cfg = RunConfig("scripted", "paper", trials=5)
    jobs = [runner.Job(s, seed, cfg) for s, seed in plan(specs, get_protocol("paper"), 5)]
    groups = group_jobs(jobs, 2)
    assert [[(j.spec.id, j.seed) for j in g] for g in groups] == [
        [(CARROT, 0), (CARROT, 1)],
        [(CARROT, 2), (CARROT, 3)],
        [(CARROT, 4)],
        [(SPOON, 0), (SPOON, 1)],
        [(SPOON, 2), (SPOON, 3)],
        [(SPOON, 4)],
    ]


def test_group_jobs_splits_an_env_evenly():
    cfg = RunConfig("scripted", "paper", trials=10)
    jobs = [runner.Job(s, seed, cfg) for s, seed in plan([ENVS[CARROT]], get_protocol("paper"), 10)]
    assert [len(g) for g in group_jobs(jobs, 8)] == [5, 5]
    assert [len(g) for g in group_jobs(jobs, 3)] == [3, 3, 2, 2]
    assert [j.seed for g in group_jobs(jobs, 4) for j in g] == list(range(10))


# -- (b), (c) act_batch over learned policies --------------------------------------------------


def _observations(env, seed, n):
    """``n`` observations of an episode from ``seed`` under a fixed action sequence."""
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    seen = [obs]
    for _ in range(n - 1):
        obs, *_ = env.step(rng.uniform(env.action_space.low, env.action_space.high))
        seen.append(obs)
    return info["task"], seen


@pytest.fixture
def one_thread():
    """One intra-op thread, as each evaluation worker has when there are as many workers as
    cores: with more, MKL splits a small matrix product between threads by its row count, and
    the rows' bits depend on it again."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_act_batch_equals_one_act_per_env_at_different_points_of_their_episodes(ckpt, one_thread):
    k, n = 3, 5
    envs = [gym.make(CARROT, image_size=16) for _ in range(k)]
    episodes = [_observations(env, seed, n) for seed, env in enumerate(envs)]
    alone = [CrossFormerPolicy(env, ckpt) for env in envs]
    batched = [CrossFormerPolicy(env, ckpt) for env in envs]
    assert len({p.batch_key() for p in batched}) == 1
    for i, (task, _) in enumerate(episodes):
        alone[i].reset(task, seed=i)
        batched[i].reset(task, seed=i)
    want = [[p.act(o) for o in obs] for p, (_, obs) in zip(alone, episodes, strict=True)]
    # Env i joins at step i, so the batch holds histories of different lengths (window 2:
    # the first frame padded, then full).
    got: list[list[np.ndarray]] = [[] for _ in range(k)]
    for t in range(n + k - 1):
        live = [i for i in range(k) if 0 <= t - i < n]
        chunks = act_batch([batched[i] for i in live], [episodes[i][1][t - i] for i in live])
        for i, chunk in zip(live, chunks, strict=True):
            got[i].append(chunk)
    # To the bit: the model's linear layers are batch-invariant (``batch_invariance``); a plain
    # ``nn.Linear`` fed one env's vector (the language projection) would sum in another order
    # alone than among three.
    for i in range(k):
        for a, b in zip(want[i], got[i], strict=True):
            assert a.dtype == b.dtype == np.float32 and a.shape == b.shape
            np.testing.assert_array_equal(b, a)
    for env in envs:
        env.close()


class _CountPredict:
    """Wraps a model's ``predict``, recording each call's batch size."""

    def __init__(self, model):
        self.predict, self.sizes = model.predict, []

    def __call__(self, batch, heads=None):
        self.sizes.append(int(batch["head_mask"].shape[0]))
        return self.predict(batch, heads=heads)


def test_act_batch_runs_one_model_forward_for_k_envs(ckpt, monkeypatch):
    model = CrossFormerPolicy.load_model(ckpt)[1]
    env = gym.make(CARROT, image_size=16)
    policies = [CrossFormerPolicy(env, ckpt) for _ in range(3)]
    obs, info = env.reset(seed=0)
    for p in policies:
        p.reset(info["task"], seed=0)
    counter = _CountPredict(model)
    monkeypatch.setattr(model, "predict", counter)
    act_batch(policies, [obs] * 3)
    assert counter.sizes == [3]
    env.close()


def test_crossformer_records_are_the_same_with_three_envs_per_worker_one_forward_a_step(
    ckpt, monkeypatch, tmp_path, one_thread
):
    model = CrossFormerPolicy.load_model(ckpt)[1]  # the one the runner's policies share
    counter = _CountPredict(model)
    monkeypatch.setattr(model, "predict", counter)
    cfg = RunConfig("crossformer", "paper", trials=3, checkpoint=ckpt, image_size=16)
    one = evaluate([ENVS[CARROT]], cfg, tmp_path / "one")
    assert set(counter.sizes) == {1} and all(e["steps"] > 0 for e in one)
    per_episode = [-(-e["steps"] // 4) for e in one]  # receding, 4 actions a chunk
    assert len(counter.sizes) == sum(per_episode)
    counter.sizes = []
    three = evaluate([ENVS[CARROT]], cfg, tmp_path / "three", envs_per_worker=3)
    assert [e["seed"] for e in three] == [0, 1, 2]
    assert _strip(three) == _strip(one)
    # One forward a step for the envs still running: all three, then fewer as episodes end.
    assert counter.sizes == [sum(q > t for q in per_episode) for t in range(max(per_episode))]


# -- (d) the default: one act per policy; the executor's split --------------------------------


def test_a_policy_that_does_not_batch_is_asked_with_act_one_by_one():
    policies, twins = [_Counting() for _ in range(3)], [_Counting() for _ in range(3)]
    policies[1].calls = twins[1].calls = 5
    observations = [{"x": 0.0}, {"x": 0.5}, {"x": -0.5}]
    chunks = act_batch(policies, observations)
    for twin, obs, chunk in zip(twins, observations, chunks, strict=True):
        np.testing.assert_array_equal(chunk, twin.act(obs))
    assert [p.calls for p in policies] == [1, 6, 1]


def test_a_batching_policy_without_its_own_act_batch_loops_over_act():
    class Keyed(_Counting):
        def batch_key(self):
            return "shared"

    calls = []

    class Logged(Keyed):
        def act(self, observation):
            calls.append(observation["x"])
            return super().act(observation)

    policies = [Logged(), Logged(), _Counting()]
    chunks = act_batch(policies, [{"x": 0.1}, {"x": 0.2}, {"x": 0.3}])
    assert calls == [0.1, 0.2]
    for chunk, x in zip(chunks, (0.1, 0.2, 0.3), strict=True):
        np.testing.assert_allclose(chunk[0], [x, x])


def test_an_unavailable_policy_fails_only_its_own_env():
    class Gone(_Counting):
        def act(self, observation):
            raise PolicyUnavailable("server gone")

    policies = [_Counting(), Gone(), _Counting()]
    chunks = act_batch(policies, [{}] * 3, errors=PolicyUnavailable)
    assert isinstance(chunks[1], PolicyUnavailable) and chunks[0].shape == chunks[2].shape == (3, 2)
    with pytest.raises(PolicyUnavailable):
        act_batch(policies, [{}] * 3)
    with pytest.raises(ValueError, match="2 policies but 1 observations"):
        act_batch(policies[:2], [{}])


@pytest.mark.parametrize("mode", ["receding", "ensemble"])
def test_needs_query_push_next_action_equals_calling_the_executor(mode):
    called = ChunkExecutor(_Counting(), mode=mode, execute=2, ensemble_k=0.3)
    split = ChunkExecutor(_Counting(), mode=mode, execute=2, ensemble_k=0.3)
    called.reset({})
    split.reset({})
    queries = []
    for t in range(7):
        obs = {"x": 0.05 * t}
        a = called(obs)
        queries.append(split.needs_query())
        if queries[-1]:
            split.push(split.policy.act(obs))
        np.testing.assert_array_equal(a, split.next_action())
    assert queries == ([True] * 7 if mode == "ensemble" else [True, False] * 3 + [True])
    assert called.policy.calls == split.policy.calls


def test_next_action_without_the_chunk_it_needs_is_an_error():
    ex = ChunkExecutor(_Counting(), execute=1)
    ex.reset({})
    with pytest.raises(RuntimeError, match="push one first"):
        ex.next_action()
    with pytest.raises(ValueError, match="action chunk of shape"):
        ex.push(np.zeros((2, 3)))


# -- (e) bad input -----------------------------------------------------------------------------


def test_fewer_than_one_env_per_worker_is_refused(tmp_path):
    cfg = RunConfig("scripted", "paper", image_size=8)
    with pytest.raises(ValueError, match="envs_per_worker must be >= 1, got 0"):
        evaluate([TOY_SPEC], cfg, tmp_path / "run", envs_per_worker=0)
    assert not (tmp_path / "run").exists()
    args = ["evaluate", "--policy", "scripted", "--suite", CARROT, "--envs-per-worker", "0"]
    env = {"COLUMNS": "200", "TERMINAL_WIDTH": "200"}
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "cli")], env=env)
    assert result.exit_code != 0 and "--envs-per-worker" in result.output
    assert not (tmp_path / "cli").exists()


# -- (d) receding execution still shows the policy every step's observation ------------------


class _Watching(_Counting):
    """``_Counting`` that notes which observations it was asked with and which it was shown."""

    def __init__(self, env=None, horizon=3):
        super().__init__(env, horizon)
        self.asked, self.shown = [], []

    def act(self, observation):
        self.asked.append(observation["x"])
        return super().act(observation)

    def observe(self, observation):
        self.shown.append(observation["x"])


def test_queued_steps_show_the_policy_their_observation_alone_and_in_a_group():
    alone = ChunkExecutor(_Watching(), execute=3)
    alone.reset({})
    for t in range(7):
        alone({"x": float(t)})
    assert alone.policy.asked == [0.0, 3.0, 6.0]
    assert alone.policy.shown == [1.0, 2.0, 4.0, 5.0]
    served = ChunkExecutor(_Watching(), execute=3)
    served.reset({})
    assert len(served.next_actions({"x": 0.0})) == 3 and served.policy.shown == []


def test_the_runner_shows_every_step_to_the_policy_k_envs_at_a_time(monkeypatch, tmp_path):
    """Through the runner's lockstep loop, K = 1 and K = 3: a policy queried every third step
    sees every step's observation once, either asked or shown."""
    watched = []

    class Toy(_Watching):
        def __init__(self, env):
            super().__init__(env, horizon=3)
            self.action_space = env.action_space

        def reset(self, task, seed=None):
            self.asked, self.shown = [], []  # this episode's
            watched.append(self)

        def act(self, observation):
            self.asked.append(len(self.asked) + len(self.shown))
            return np.zeros((self.horizon, 2))

        def observe(self, observation):
            self.shown.append(len(self.asked) + len(self.shown))

    monkeypatch.setattr(runner, "make_policy", lambda name, env, **kw: Toy(env))
    cfg = RunConfig("toy", "paper", trials=3, image_size=8)
    for k in (1, 3):
        watched = []
        records = evaluate([TOY_SPEC], cfg, tmp_path / f"k{k}", envs_per_worker=k)
        steps = sum(r["steps"] for r in records)
        assert len(watched) == 3 and sum(len(p.asked + p.shown) for p in watched) == steps > 9
        for p in watched:
            assert sorted(p.asked + p.shown) == list(range(len(p.asked + p.shown)))
            assert p.asked == list(range(0, len(p.asked) * 3, 3))


def test_the_crossformer_history_holds_consecutive_steps_under_receding_execution(ckpt, tmp_path):
    """Run through the runner's lockstep loop: the window the model reads at a query is the last
    ``window`` steps, not the last ``window`` queries."""
    env = gym.make(CARROT, image_size=16)
    policy = CrossFormerPolicy(env, checkpoint=ckpt)
    executor = ChunkExecutor(policy, execute=4)
    obs, info = env.reset(seed=0)
    executor.reset(info["task"], seed=0)
    seen = []
    for _ in range(9):
        seen.append(obs["image_primary"].copy())
        action = executor(obs)
        obs, *_ = env.step(action)
    window = policy.config.window
    kept = [f["image_primary"] for f in policy._history]
    assert len(kept) == min(window, 9)
    for got, want in zip(kept, seen[-len(kept) :], strict=True):
        np.testing.assert_array_equal(got, want)
    env.close()


def test_batch_invariant_linear_rows_do_not_depend_on_the_row_count(one_thread):
    """A plain ``nn.Linear`` may give a row other bits alone than among many (a matrix-vector
    kernel for few rows, where this CPU switches); the batch-invariant one gives the same bits at
    every row count, and shares the plain one's parameters."""
    import torch

    from crossformer_bench.policies.batch_invariance import (
        BatchInvariantLinear,
        make_batch_invariant,
    )

    torch.manual_seed(0)
    plain = torch.nn.Linear(384, 128)
    model = make_batch_invariant(torch.nn.Sequential(plain, torch.nn.ReLU()))
    swapped = model[0]
    assert type(swapped) is BatchInvariantLinear and swapped.weight is plain.weight
    x = torch.randn(64, 384)
    with torch.no_grad():
        ref = swapped(x)
        torch.testing.assert_close(ref, torch.nn.functional.linear(x, plain.weight, plain.bias))
        for rows in (1, 2, 3, 4, 5, 7, 8, 9, 16, 17, 33):
            assert torch.equal(swapped(x[:rows]), ref[:rows]), rows
            assert torch.equal(swapped(x[:rows].reshape(rows, 1, 384))[:, 0], ref[:rows])
            assert torch.equal(swapped(x[rows : rows + 1]), ref[rows : rows + 1]), rows


def _switching_linear(below: int | None):
    """``F.linear`` as a CPU whose kernel sums another way below ``below`` rows (in float64 and
    rounded), or, with ``None``, at every row count (its result scaled by a count-dependent
    factor): the kernels a row floor must cope with, whatever this machine's are."""
    import torch

    real = torch.nn.functional.linear

    def linear(x, weight, bias=None):
        n = x.shape[0]
        if below is None:
            return real(x, weight, bias) * (1 + 1e-6 * n)
        if n < below:
            out = x.double() @ weight.double().T
            return (out + bias.double() if bias is not None else out).float()
        return real(x, weight, bias)

    return linear


@pytest.mark.parametrize("below, floor", [(8, 8), (40, 64), (None, None)])
def test_the_row_floor_is_found_for_the_kernel_this_cpu_has(below, floor, one_thread, monkeypatch):
    """A kernel that switches below 8 rows (AVX2 switches below 4, AVX-512 above that) is padded
    to 8; one that switches past the largest floor probed, or never stops depending on the
    count, runs one row a call: either way every row's bits are its bits among many."""
    import torch

    from crossformer_bench.policies import batch_invariance as bi

    monkeypatch.setattr(bi, "_FLOORS", {})
    monkeypatch.setattr(bi.F, "linear", _switching_linear(below))
    torch.manual_seed(0)
    layer = bi.make_batch_invariant(torch.nn.Sequential(torch.nn.Linear(48, 16)))[0]
    x = torch.randn(80, 48)
    with torch.no_grad(), pytest.warns(UserWarning) if floor is None else _no_warning():
        ref = torch.cat([layer(x[:40]), layer(x[40:])])
    assert list(bi.probed_floors().values()) == [floor]
    with torch.no_grad():
        for rows in (1, 2, 3, 7, 8, 9, 39, 41):
            assert torch.equal(layer(x[:rows]), ref[:rows]), rows
            assert torch.equal(layer(x[5 : 5 + rows]), ref[5 : 5 + rows]), rows
        if below is not None:  # the floor is a real one: a plain call below it differs
            assert not torch.equal(bi.F.linear(x[:1], layer.weight, layer.bias), ref[:1])


def test_a_zero_layer_met_first_does_not_set_the_floor_of_its_shape(one_thread, monkeypatch):
    """A floor is cached per shape and probed with random parameters: a zero-initialised layer
    (a FiLM projection) gives the bias at any count, and had it set the floor of its shape to 1,
    every later layer of that shape would take the few-row kernel alone (found on this CPU: a
    CrossFormer test's FiLM layer broke the conv BC's batch invariance after it)."""
    import torch

    from crossformer_bench.policies import batch_invariance as bi

    monkeypatch.setattr(bi, "_FLOORS", {})
    monkeypatch.setattr(bi.F, "linear", _switching_linear(8))
    zero = torch.nn.Linear(48, 16)
    torch.nn.init.zeros_(zero.weight)
    torch.nn.init.zeros_(zero.bias)
    torch.manual_seed(0)
    layers = bi.make_batch_invariant(torch.nn.Sequential(zero, torch.nn.Linear(48, 16)))
    x = torch.randn(80, 48)
    with torch.no_grad():
        layers[0](x[:1])
        assert list(bi.probed_floors().values()) == [8]
        ref = layers[1](x)
        for rows in (1, 2, 3, 7, 9):
            assert torch.equal(layers[1](x[:rows]), ref[:rows]), rows


def _no_warning():
    import contextlib
    import warnings

    @contextlib.contextmanager
    def ctx():
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            yield

    return ctx()


@pytest.mark.parametrize(
    "cin, cout, size, kernel, stride, padding",
    [(3, 32, 64, 7, 2, 3), (32, 32, 16, 3, 1, 1), (64, 64, 8, 3, 2, 1), (32, 16, 4, 1, 1, 0)],
)
def test_batch_invariant_conv_images_do_not_depend_on_the_image_count(
    cin, cout, size, kernel, stride, padding, one_thread
):
    """The encoders' kinds of convolution (a stem, 3x3 blocks, a 1x1 reduction) give an image
    the same bits alone as among 16, once made batch-invariant; the swap keeps the parameters."""
    import torch

    from crossformer_bench.policies.batch_invariance import make_batch_invariant

    torch.manual_seed(0)
    conv = torch.nn.Conv2d(cin, cout, kernel, stride, padding)
    swapped = make_batch_invariant(torch.nn.Sequential(conv))[0]
    assert swapped.weight is conv.weight and swapped.bias is conv.bias
    x = torch.randn(16, cin, size, size)
    with torch.no_grad():
        ref = swapped(x)
        torch.testing.assert_close(ref, conv(x), rtol=1e-5, atol=1e-5)
        for n in (1, 2, 3, 5, 8, 9, 15):
            assert torch.equal(swapped(x[:n]), ref[:n]), n
            assert torch.equal(swapped(x[n : n + 1]), ref[n : n + 1]), n

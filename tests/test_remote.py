"""Remote policies: the openpi wire format, serve against remote (same scores as in process), and
every way a server or a client can misbehave."""

import json
import threading

import gymnasium as gym
import msgpack
import numpy as np
import pytest
from typer.testing import CliRunner
from websockets.sync.client import connect
from websockets.sync.server import serve

import crossformer_bench  # noqa: F401  (registers the envs)
from crossformer_bench.cli import app
from crossformer_bench.evaluation import RunConfig, evaluate
from crossformer_bench.policies import ChunkExecutor, PolicyUnavailable, make_policy
from crossformer_bench.serve import PolicyServer
from crossformer_bench.spec import ENVS
from crossformer_bench.wire import WireError, packb, unpackb

CARROT = "CrossFormer/WidowX-CarrotOnPlate-v0"
SPOON = "CrossFormer/WidowX-SpoonOnCloth-v0"


@pytest.fixture
def server():
    srv = PolicyServer("scripted", port=0).start()
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    yield srv
    srv.shutdown()
    thread.join(5)


def _url(srv) -> str:
    return f"ws://127.0.0.1:{srv.port}"


def _fake_server(handler):
    """A bare websocket server running ``handler(ws)`` per connection; (server, url)."""
    srv = serve(handler, "127.0.0.1", 0, compression=None)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv, f"ws://127.0.0.1:{srv.socket.getsockname()[1]}"


def _first_act_fails(url, image_size, match, **kwargs):
    """A remote policy on CarrotOnPlate at ``image_size`` raises ``match`` on its first act."""
    env = gym.make(CARROT, image_size=image_size)
    remote = make_policy("remote", env, url=url, **kwargs)
    obs, info = env.reset(seed=0)
    remote.reset(info["task"], seed=0)
    with pytest.raises(PolicyUnavailable, match=match):
        remote.act(obs)
    remote.close()
    env.close()


def _episode(policy, env, seed):
    executor = ChunkExecutor(policy, **policy.chunk_execution())
    obs, info = env.reset(seed=seed)
    executor.reset(info["task"], seed=seed)
    steps = 0
    while True:
        obs, _, terminated, truncated, info = env.step(executor(obs))
        steps += 1
        if terminated or truncated:
            return info["score"], steps


def test_wire_round_trips_arrays_and_reads_openpi_messages():
    msg = {
        "image": np.arange(12, dtype=np.uint8).reshape(2, 2, 3),
        "state": np.array([0.5, -1.0], dtype=np.float32),
        "nested": {"flag": np.bool_(True), "n": np.int64(7)},
        "prompt": "put the carrot on the plate",
    }
    back = unpackb(packb(msg))
    np.testing.assert_array_equal(back["image"], msg["image"])
    assert back["image"].dtype == np.uint8 and back["state"].dtype == np.float32
    assert back["nested"]["n"] == 7 and back["prompt"] == msg["prompt"]
    # An array as openpi's msgpack_numpy writes it (binary keys, dtype string, shape list).
    a = np.linspace(0, 1, 6).reshape(3, 2)
    openpi = {b"__ndarray__": True, b"data": a.tobytes(), b"dtype": a.dtype.str, b"shape": a.shape}
    data = msgpack.packb({"actions": openpi}, use_bin_type=True)
    np.testing.assert_array_equal(unpackb(data)["actions"], a)


@pytest.mark.parametrize(
    "bad",
    [
        b"\xc1 not msgpack",
        msgpack.packb({b"__ndarray__": True, b"data": b"\x00" * 8, b"dtype": "|O", b"shape": [1]}),
        msgpack.packb({b"__ndarray__": True, b"data": b"\x00" * 3, b"dtype": "<f4", b"shape": [2]}),
    ],
    ids=["garbage", "object dtype", "short buffer"],
)
def test_wire_refuses_garbage_object_arrays_and_short_buffers(bad):
    with pytest.raises(WireError):
        unpackb(bad)
    with pytest.raises(WireError):
        packb({"x": np.array([object()])})


def test_serve_and_remote_reproduce_in_process_scores(server, tmp_path):
    env = gym.make(CARROT, image_size=32)
    remote = make_policy("remote", env, url=_url(server))
    local = make_policy("scripted", env)
    for seed in (0, 1):
        assert _episode(remote, env, seed) == _episode(local, env, seed)
    assert remote.metadata["server"] == "crossformer-bench"
    assert remote.metadata["policy"] == "scripted"
    remote.close()
    env.close()
    # The same through the runner, on the suite's envs.
    specs = [ENVS[CARROT], ENVS[SPOON]]
    a = evaluate(specs, RunConfig("scripted", "paper", trials=2, image_size=32), tmp_path / "a")
    cfg = RunConfig("remote", "paper", trials=2, image_size=32, url=_url(server))
    b = evaluate(specs, cfg, tmp_path / "b")
    key = [(e["env_id"], e["seed"], e["success"], e["score"], e["steps"]) for e in a]
    assert key == [(e["env_id"], e["seed"], e["success"], e["score"], e["steps"]) for e in b]


def test_a_dropped_connection_reconnects_and_catches_the_server_up(server):
    env = gym.make(CARROT, image_size=32)
    local = _episode(make_policy("scripted", env), env, 3)
    remote = make_policy("remote", env, url=_url(server))
    executor = ChunkExecutor(remote)
    obs, info = env.reset(seed=3)
    executor.reset(info["task"], seed=3)
    steps = 0
    while True:
        if steps == 10:
            remote._ws.close()  # the network drops mid-episode
        obs, _, terminated, truncated, info = env.step(executor(obs))
        steps += 1
        if terminated or truncated:
            break
    assert (info["score"], steps) == local  # the server replayed the episode's actions
    remote.close()
    env.close()


def test_a_server_that_dies_mid_episode_fails_that_episode_and_the_run_goes_on(tmp_path):
    served = {"requests": 0}
    zeros = np.zeros((1, 7), np.float32)

    def handler(ws):
        if served["requests"] >= 3:
            ws.close()  # gone: later connections get nothing
            return
        ws.send(packb({"server": "dying"}))
        for _ in ws:
            served["requests"] += 1
            ws.send(packb({"actions": zeros}))
            if served["requests"] >= 3:
                ws.close()
                return

    srv, url = _fake_server(handler)
    cfg = RunConfig("remote", "paper", trials=2, image_size=32, url=url)
    episodes = evaluate([ENVS[CARROT]], cfg, tmp_path / "run")
    srv.shutdown()
    assert [e["seed"] for e in episodes] == [0, 1]
    assert all(e["score"] == 0.0 and not e["success"] for e in episodes)
    assert "policy server" in episodes[0]["error"] and episodes[0]["steps"] == 3


def test_a_server_that_stops_answering_times_out():
    def handler(ws):
        ws.send(packb({"server": "silent"}))
        for _ in ws:
            pass  # reads and never answers

    srv, url = _fake_server(handler)
    _first_act_fails(url, 32, "did not answer within 0.5 s", timeout=0.5)
    srv.shutdown()


def test_garbage_from_a_client_is_refused_and_the_server_keeps_serving(server):
    with connect(_url(server)) as ws:
        assert unpackb(ws.recv(timeout=5))["policy"] == "scripted"
        ws.send(b"\xc1\xc1 garbage")
        reason = ws.recv(timeout=5)
        assert isinstance(reason, str) and "bad request" in reason and "msgpack" in reason
    with connect(_url(server)) as ws:
        ws.recv(timeout=5)
        ws.send(packb({"image_primary": np.zeros((2, 2, 3), np.uint8)}))  # no control map
        assert "crossformer_bench" in ws.recv(timeout=5)
    with connect(_url(server)) as ws:
        ws.recv(timeout=5)
        request = {
            "image_primary": np.zeros((5, 5, 3), np.uint8),  # the wrong size
            "crossformer_bench": {
                "env_id": CARROT,
                "seed": 0,
                "image_size": 32,
                "episode_start": True,
            },
        }
        ws.send(packb(request))
        assert "expected an array (32, 32, 3)" in ws.recv(timeout=5)
    with connect(_url(server)) as ws:
        ws.recv(timeout=5)
        request["crossformer_bench"] = {**request["crossformer_bench"], "image_size": 10**6}
        ws.send(packb(request))
        assert "image_size must be in [8, 1024]" in ws.recv(timeout=5)
    env = gym.make(CARROT, image_size=32)  # and a proper client is still served
    remote = make_policy("remote", env, url=_url(server))
    assert _episode(remote, env, 0)[0] == 1.0
    remote.close()
    env.close()


def test_cli_needs_a_reachable_url_for_remote_and_refuses_one_elsewhere(tmp_path):
    runner = CliRunner()
    r = runner.invoke(app, ["evaluate", "--policy", "remote", "--suite", CARROT])
    assert r.exit_code != 0 and "needs --url" in r.output
    r = runner.invoke(
        app, ["evaluate", "--policy", "remote", "--url", "ws://127.0.0.1:9", "--suite", CARROT]
    )
    assert r.exit_code != 0 and "cannot reach the policy server" in r.output
    r = runner.invoke(
        app, ["evaluate", "--policy", "random", "--url", "ws://x:1", "--suite", CARROT]
    )
    assert r.exit_code != 0 and "takes no --url" in r.output


def test_a_served_checkpoints_image_size_is_announced_and_enforced(tmp_path):
    srv = PolicyServer("scripted", port=0, image_size=32).start()
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    url = _url(srv)
    _first_act_fails(url, 48, "trained at 32 px")  # the client's env renders another size
    runner = CliRunner()
    args = ["evaluate", "--policy", "remote", "--url", url, "--suite", CARROT, "--trials", "1"]
    r = runner.invoke(app, [*args, "--image-size", "48", "--out", str(tmp_path / "a")])
    assert r.exit_code != 0 and "trained at 32 px" in r.output
    r = runner.invoke(app, [*args, "--out", str(tmp_path / "b")])  # adopts the server's size
    assert r.exit_code == 0, r.output
    run = json.loads((tmp_path / "b" / "run.json").read_text())
    assert run["image_size"] == 32 and run["url"] == url
    assert run["server_metadata"]["image_size"] == 32
    srv.shutdown()

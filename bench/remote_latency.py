"""What serving a policy costs: ``act`` through ``crossformer-bench serve`` (a separate process on
this machine, websocket + msgpack) against the same policy called in process, as a ratio.

Usage: ``python bench/remote_latency.py [--policy random] [--env ID] [--image-size 64]
[--calls 200]``. Both sides see the same observations (one env, reset once); the remote side's
first call (the server building its env and policy) is left out of the timing.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np

import crossformer_bench  # noqa: F401  (registers the envs)
from crossformer_bench.policies import make_policy

SERVER = """
import sys
from crossformer_bench.serve import PolicyServer
srv = PolicyServer(sys.argv[1], port=0).start()
print(srv.port, flush=True)
srv.serve_forever()
"""


def time_calls(policy, obs, calls: int) -> np.ndarray:
    out = []
    for _ in range(calls):
        t0 = time.perf_counter()
        policy.act(obs)
        out.append(time.perf_counter() - t0)
    return 1000.0 * np.asarray(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", default="random")
    parser.add_argument("--env", default="CrossFormer/WidowX-CarrotOnPlate-v0")
    parser.add_argument("--image-size", type=int, default=64)
    parser.add_argument("--calls", type=int, default=200)
    args = parser.parse_args()
    server = subprocess.Popen(
        [sys.executable, "-c", SERVER, args.policy], stdout=subprocess.PIPE, text=True
    )
    try:
        port = int(server.stdout.readline())
        env = gym.make(args.env, image_size=args.image_size)
        obs, info = env.reset(seed=0)
        local = make_policy(args.policy, env)
        local.reset(info["task"], seed=0)
        remote = make_policy("remote", env, url=f"ws://127.0.0.1:{port}")
        remote.reset(info["task"], seed=0)
        remote.act(obs)  # the server builds its env and policy
        remote.reset(info["task"], seed=0)
        t_local = time_calls(local, obs, args.calls)
        t_remote = time_calls(remote, obs, args.calls)
        remote.close()
        env.close()
    finally:
        server.terminate()
        server.wait(10)
    print(f"{args.policy} on {args.env} at {args.image_size} px, {args.calls} calls each")
    print("| call | median ms | p90 ms |")
    print("| --- | --- | --- |")
    for name, t in (("in process", t_local), ("remote (serve, localhost)", t_remote)):
        print(f"| {name} | {np.median(t):.3f} | {np.percentile(t, 90):.3f} |")
    print(f"remote / in process (median): {np.median(t_remote) / np.median(t_local):.1f}x")


if __name__ == "__main__":
    main()

"""Datasets: shards, manifest, generators (atomic, resumable), mixtures, windows, recordings."""

import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import h5py
import numpy as np
import pytest

from crossformer_bench import spec
from crossformer_bench.data.datasets import DATASETS, get_dataset
from crossformer_bench.data.format import (
    MANIFEST,
    DatasetError,
    Episode,
    compute_stats,
    open_shard,
    read_manifest,
    sha256,
    shard_name,
    verify_shards,
    write_manifest,
    write_shard,
)
from crossformer_bench.data.generate import GenerateConfig, GeneratorConfigMismatch, generate
from crossformer_bench.data.mixture import PAPER_MIXTURE, Mixture, get_mixture, paper_mixture
from crossformer_bench.data.viewer import view_episode
from crossformer_bench.data.windows import TrainingWindows, collate_windows, mixture_sampler

FAST = "widowx_sim"  # short episodes: a few seconds for a tiny dataset


# ----- hand-built datasets -----------------------------------------------------------------------
def _episode(dataset: str, n: int, offset: float = 0.0, language: str = "do it") -> Episode:
    """An episode whose frame t shows the value t in every pixel and whose action t is t."""
    ds = get_dataset(dataset)
    emb = spec.EMBODIMENTS[ds.embodiment]
    head = spec.HEADS[emb.head]
    ep = Episode(ds.env_ids[0], 0, {"env_id": ds.env_ids[0], "language_instruction": language})
    for t in range(n):
        for cam in emb.cameras:
            ep.obs.setdefault(cam, []).append(np.full((8, 8, 3), t, np.uint8))
        if emb.proprio:
            ep.obs.setdefault(emb.proprio, []).append(
                np.full(spec.PROPRIO_DIMS[emb.proprio], t, np.float32)
            )
        ep.actions.append(np.full(head.action_dim, t + offset, np.float32))
        ep.rewards.append(0.0)
    return ep


def _hand_built(
    root: Path,
    dataset: str,
    lengths: list[int],
    goal_rows: tuple[int, ...] = (),
    second_env: tuple[int, ...] = (),
    **kw,
) -> Path:
    """A complete dataset folder of hand-built episodes, one shard per two episodes; the
    episodes numbered in ``goal_rows`` are a goal-image row's (no instruction, a recorded goal
    image of value 200 on each camera), those in ``second_env`` recorded by the dataset's
    second env."""
    root.mkdir(parents=True, exist_ok=True)
    ds = get_dataset(dataset)
    shards = []
    eps = [(i, _episode(dataset, n, **kw)) for i, n in enumerate(lengths)]
    for i in second_env:
        eps[i][1].env_id = eps[i][1].attrs["env_id"] = ds.env_ids[1]
    for i in goal_rows:
        ep = eps[i][1]
        ep.attrs["language_instruction"] = ""
        cams = spec.EMBODIMENTS[ds.embodiment].cameras
        ep.task = {cam: np.full((8, 8, 3), 200, np.uint8) for cam in cams}
    for j in range(0, len(eps), 2):
        path = root / shard_name(j // 2)
        write_shard(path, dataset, eps[j : j + 2])
        frames = sum(len(e) for _, e in eps[j : j + 2])
        shards.append(
            {
                "file": path.name,
                "index": j // 2,
                "episodes": len(eps[j : j + 2]),
                "frames": frames,
                "attempts": 2,
                "seeds": [],
                "env_ids": [],
                "sha256": sha256(path),
            }
        )
    write_manifest(
        root,
        {
            "dataset": dataset,
            "embodiment": ds.embodiment,
            "paper_dataset": ds.paper_dataset,
            "shards": shards,
            "complete": True,
            "episodes": len(eps),
        },
    )
    proprio = (ds.proprio,) if ds.proprio else ()
    (root / "stats.json").write_text(json.dumps(compute_stats(root, proprio)))
    return root


def test_shard_round_trip_reads_with_h5py_alone(tmp_path):
    ep = _episode(FAST, 6)
    ep.task = {"image_primary": np.full((8, 8, 3), 9, np.uint8)}
    ep.info = {"tcp_pos": [np.ones(3, np.float32)] * 6}
    path = tmp_path / shard_name(0)
    write_shard(path, FAST, [(3, ep)])
    assert not list(tmp_path.glob("*.tmp"))
    with h5py.File(path, "r") as f:  # plain h5py, as docs/DATASETS.md documents
        g = f["data/demo_3"]
        assert g.attrs["num_samples"] == 6 and g.attrs["language_instruction"] == "do it"
        assert g["obs/image_primary"].shape == (6, 8, 8, 3)
        assert g["obs/image_primary"].compression == "gzip"
        np.testing.assert_array_equal(g["obs/image_primary"][4], np.full((8, 8, 3), 4))
        np.testing.assert_array_equal(g["actions"][:, 0], np.arange(6))
        assert g["dones"][()].tolist() == [False] * 5 + [True]
        assert g["task/image_primary"][0, 0, 0] == 9 and g["info/tcp_pos"].shape == (6, 3)


def test_stats_have_every_summary_per_dimension(tmp_path):
    root = _hand_built(tmp_path / "a", "aloha_sim", [10, 20])
    stats = json.loads((root / "stats.json").read_text())
    assert set(stats) == {"actions", "proprio_bimanual"}
    s = stats["actions"]
    assert {"mean", "std", "min", "max", "p01", "p99"} <= set(s) and len(s["mean"]) == 14
    frames = np.r_[np.arange(10), np.arange(20)]
    assert s["mean"][0] == pytest.approx(frames.mean()) and s["max"][0] == 19
    assert s["p99"][0] == pytest.approx(np.percentile(frames, 99))


def test_truncated_or_corrupt_shard_names_the_file(tmp_path):
    root = _hand_built(tmp_path / "a", FAST, [5, 5])
    shard = root / shard_name(0)
    shard.write_bytes(shard.read_bytes()[:1000])
    with pytest.raises(DatasetError, match=str(shard)):
        open_shard(shard)
    with pytest.raises(DatasetError, match="checksum mismatch"):
        verify_shards(root)
    with pytest.raises(DatasetError, match="shard_00000.hdf5"):
        TrainingWindows({FAST: root}, get_mixture(f"single:{FAST}"))
    other = tmp_path / "x.hdf5"
    with h5py.File(other, "w") as f:
        f.create_group("something")
    with pytest.raises(DatasetError, match="not a crossformer-bench shard"):
        open_shard(other)
    (root / MANIFEST).write_text("{not json")
    with pytest.raises(DatasetError, match="malformed manifest"):
        read_manifest(root)


# ----- generators --------------------------------------------------------------------------------
def _actions(root: Path) -> dict[str, np.ndarray]:
    out = {}
    for shard in read_manifest(root)["shards"]:
        with open_shard(root / shard["file"]) as f:
            out |= {k: g["actions"][()] for k, g in f["data"].items()}
    return out


def test_generate_keeps_successes_and_resumes_identically(tmp_path):
    cfg = GenerateConfig(FAST, 4, image_size=16, shard_episodes=2)
    m = generate(cfg, tmp_path / "a")
    assert m["episodes"] == 4 and m["complete"] and len(m["shards"]) == 2
    assert 0 < m["success_rate"] <= 1.0
    verify_shards(tmp_path / "a")
    with open_shard(tmp_path / "a" / shard_name(1)) as f:
        g = f["data/demo_3"]
        assert g.attrs["success"] and g.attrs["env_id"] == DATASETS[FAST].env_ids[3]
        assert g["obs/image_primary"].shape[1:] == (16, 16, 3)
    full = _actions(tmp_path / "a")
    # Lose the last shard as a kill before its rename would: the rerun writes it again, the same.
    manifest = read_manifest(tmp_path / "a")
    manifest["shards"] = manifest["shards"][:1]
    manifest["complete"] = False
    write_manifest(tmp_path / "a", manifest)
    (tmp_path / "a" / shard_name(1)).unlink()
    again = generate(cfg, tmp_path / "a")
    assert again["episodes"] == 4
    for k, v in _actions(tmp_path / "a").items():
        np.testing.assert_array_equal(v, full[k])


def test_generate_refuses_other_arguments_and_bad_input(tmp_path):
    generate(GenerateConfig(FAST, 2, image_size=16, shard_episodes=2), tmp_path / "a")
    with pytest.raises(GeneratorConfigMismatch, match="noise"):
        generate(
            GenerateConfig(FAST, 2, noise=0.3, image_size=16, shard_episodes=2), tmp_path / "a"
        )
    with pytest.raises(GeneratorConfigMismatch, match="plan_version: 2 there, 1 now"):
        generate(
            GenerateConfig(FAST, 2, image_size=16, shard_episodes=2, plan_version=1), tmp_path / "a"
        )
    with pytest.raises(ValueError, match="nav_layouts must be"):
        generate(GenerateConfig(FAST, 2, nav_layouts="test"), tmp_path / "c")
    with pytest.raises(ValueError, match="unknown dataset"):
        generate(GenerateConfig("nope", 2), tmp_path / "b")
    with pytest.raises(ValueError, match="zero-shot"):
        get_dataset("tello_sim")


def test_a_failed_rename_leaves_no_shard_and_the_old_ones_intact(tmp_path, monkeypatch):
    cfg = GenerateConfig(FAST, 4, image_size=16, shard_episodes=2)
    import crossformer_bench.data.format as fmt

    real = os.replace  # the same function the manifest's atomic write uses

    def dying_replace(src, dst):
        if str(dst).endswith(shard_name(1)):
            raise KeyboardInterrupt  # killed between writing the second shard and its rename
        real(src, dst)

    monkeypatch.setattr(fmt.os, "replace", dying_replace)
    with pytest.raises(KeyboardInterrupt):
        generate(cfg, tmp_path / "a")
    monkeypatch.setattr(fmt.os, "replace", real)
    assert [p.name for p in (tmp_path / "a").glob("*.hdf5")] == [shard_name(0)]
    verify_shards(tmp_path / "a")
    assert generate(cfg, tmp_path / "a")["episodes"] == 4
    assert not list((tmp_path / "a").glob("*.tmp"))


def test_killed_generate_command_resumes_to_the_same_whole_episodes(tmp_path):
    out = tmp_path / "ds"
    cmd = [
        str(Path(sys.executable).with_name("crossformer-bench")),
        "generate",
        FAST,
        "--episodes",
        "6",
        "--out",
        str(out),
        "--image-size",
        "16",
        "--shard-episodes",
        "1",
    ]
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(out.glob("shard_*.hdf5"))) < 2:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert read_manifest(out)["episodes"] < 6  # it was killed mid-run
    for shard in read_manifest(out)["shards"]:  # whatever is listed is whole
        with open_shard(out / shard["file"]) as f:
            assert len(f["data"]) == shard["episodes"]
    assert subprocess.run(cmd, env=env, capture_output=True).returncode == 0
    m = read_manifest(out)
    assert m["episodes"] == 6 and m["complete"]
    verify_shards(out)


# ----- mixtures ----------------------------------------------------------------------------------
def test_paper_mixture_follows_the_paper_table():
    mix = paper_mixture()
    assert sum(mix.weights.values()) == pytest.approx(1.0)
    by_paper = Counter(DATASETS[n].paper_dataset for n in mix.weights)
    total = sum(PAPER_MIXTURE[p] for p in by_paper)
    for name, w in mix.weights.items():
        paper = DATASETS[name].paper_dataset
        assert w == pytest.approx(PAPER_MIXTURE[paper] / by_paper[paper] / total)
    assert mix.weights["widowx_sim"] == pytest.approx(2 * mix.weights["franka_sim"])  # 17 vs 8.5


def test_mixture_has_no_zero_shot_data_and_many_embodiments():
    embodiments = {DATASETS[n].embodiment for n in get_mixture("crossformer_paper").weights}
    assert "Tello" not in embodiments
    assert {"WidowX", "Franka", "ALOHA", "LoCoBot", "Go1"} <= embodiments


def test_mixture_names_and_errors():
    assert get_mixture(f"single:{FAST}").weights == {FAST: 1.0}
    assert sum(get_mixture("uniform").weights.values()) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="unknown mixture"):
        get_mixture("bogus")
    with pytest.raises(ValueError, match="weights must sum to 1"):
        Mixture("bad", {"a": 0.5})
    assert get_mixture("crossformer_paper").restricted([FAST, "aloha_sim"]).weights == {
        FAST: pytest.approx(0.5),
        "aloha_sim": pytest.approx(0.5),
    }
    arms = get_mixture("head:single_arm").weights
    assert set(arms) == {n for n, d in DATASETS.items() if d.head == "single_arm"}
    paper = get_mixture("crossformer_paper").weights
    assert arms["widowx_sim"] / arms["franka_sim"] == pytest.approx(
        paper["widowx_sim"] / paper["franka_sim"]
    )
    with pytest.raises(ValueError, match="no dataset of head 'legs'"):
        get_mixture("head:legs")
    both = get_mixture("head:single_arm,nav").weights
    assert {DATASETS[n].head for n in both} == {"single_arm", "nav"}
    assert sum(both.values()) == pytest.approx(1.0)
    uncap = get_mixture("task:CrossFormer/ALOHA-Uncap-v0")
    assert uncap.weights == {"aloha_sim": 1.0}
    assert uncap.env_ids == {"CrossFormer/ALOHA-Uncap-v0"}
    assert get_mixture("crossformer_paper").env_ids is None
    two = get_mixture("task:CrossFormer/ALOHA-Uncap-v0,CrossFormer/WidowX-SpoonOnCloth-v0")
    assert set(two.weights) == {"aloha_sim", "widowx_sim"}
    assert two.restricted(["aloha_sim"]).env_ids == two.env_ids
    with pytest.raises(ValueError, match="no dataset records CrossFormer/Tello"):
        get_mixture("task:CrossFormer/Tello-Nope-v0")


def test_a_task_mixture_keeps_only_its_envs_episodes(tmp_path):
    ds = get_dataset(FAST)
    root = _hand_built(tmp_path / FAST, FAST, [6, 7, 8, 9], second_env=(1, 3))
    mix = Mixture("t", {FAST: 1.0}, frozenset({ds.env_ids[1]}))
    w = TrainingWindows({FAST: root}, mix, window=2)
    assert [e[2] for e in w.sources[0].episodes] == [7, 9]
    assert {w.env_id_of(i) for i in range(len(w))} == {ds.env_ids[1]}
    assert len(TrainingWindows({FAST: root}, mix, window=2, split="val")) in (7, 9)
    none = Mixture("t", {FAST: 1.0}, frozenset({ds.env_ids[2]}))
    with pytest.raises(DatasetError, match=f"no episode recorded by {ds.env_ids[2]}"):
        TrainingWindows({FAST: root}, none, window=2)


# ----- training windows --------------------------------------------------------------------------
@pytest.fixture(scope="module")
def two_datasets(tmp_path_factory):
    root = tmp_path_factory.mktemp("mix")
    return {
        FAST: _hand_built(root / FAST, FAST, [12, 7, 9]),
        "aloha_sim": _hand_built(root / "aloha_sim", "aloha_sim", [30, 40]),
    }


def test_sampler_draws_datasets_by_mixture_weight(two_datasets):
    mix = Mixture("test", {FAST: 0.8, "aloha_sim": 0.2})
    windows = TrainingWindows(two_datasets, mix)
    draws = list(mixture_sampler(windows, 20_000, seed=1))
    share = np.mean([windows.locate(i)[0] == 0 for i in draws])
    assert abs(share - 0.8) < 0.02


def test_window_padding_chunk_and_masks_on_a_hand_built_episode(two_datasets):
    mix = Mixture("test", {FAST: 0.5, "aloha_sim": 0.5})
    w = TrainingWindows(two_datasets, mix, window=5)
    stats = json.loads((two_datasets[FAST] / "stats.json").read_text())["actions"]
    mean, std = stats["mean"][0], stats["std"][0]
    s = w[1]  # widowx episode 0 (12 frames), frame 1
    obs = s["observation"]
    assert obs["timestep_pad_mask"].tolist() == [False, False, False, True, True]
    assert [int(f[0, 0, 0]) for f in obs["image_primary"]] == [0, 0, 0, 0, 1]
    assert obs["pad_mask_dict"]["image_primary"].all()
    assert not obs["pad_mask_dict"]["image_high"].any() and not obs["image_high"].any()
    assert not obs["pad_mask_dict"]["proprio_bimanual"].any()
    assert s["action"].shape == (5, 100, 14)  # padded to ALOHA's chunk and dimension
    assert s["action_pad_mask"][:3].sum() == 0  # padded timesteps have no target
    np.testing.assert_allclose(s["action"][4, :4, 0] * std + mean, [1, 2, 3, 4], atol=1e-5)
    assert s["action_pad_mask"][4, :4, :7].all() and not s["action_pad_mask"][4, 4:].any()
    assert not s["action_pad_mask"][4, :, 7:].any()
    assert s["head_mask"].tolist() == [h == "single_arm" for h in spec.HEADS]
    end = w[10]  # frame 10 of 12: the chunk runs past the end
    np.testing.assert_allclose(end["action"][4, :4, 0] * std + mean, [10, 11, 11, 11], atol=1e-5)
    assert end["action_pad_mask"][4, :4, 0].tolist() == [True, True, False, False]


def test_goal_is_a_future_frame_and_language_or_goal_is_masked(two_datasets):
    w = TrainingWindows(two_datasets, Mixture("test", {FAST: 1.0}), window=2)
    dropped = Counter()
    for i in range(len(w)):
        _, ei, t = w.locate(i)
        s = w[i]
        n = w.sources[0].episodes[ei][2]
        assert t <= int(s["task"]["image_primary"][0, 0, 0]) < n
        m = s["task"]["pad_mask_dict"]
        assert m["language_instruction"] != m["image_primary"]  # exactly one of the two
        dropped[m["language_instruction"]] += 1
    assert dropped[True] > 5 and dropped[False] > 5
    again = TrainingWindows({FAST: w.sources[0].root}, w.mixture, window=2)
    for i in range(len(w)):  # the draws are fixed by the index: the same in any worker
        assert again[i]["task"]["pad_mask_dict"] == w[i]["task"]["pad_mask_dict"]


def test_protocol_conditioning_gives_each_episode_its_rows_task(tmp_path):
    root = _hand_built(tmp_path / FAST, FAST, [6, 8], goal_rows=(1,))
    mix = Mixture("test", {FAST: 1.0})
    protocol = TrainingWindows({FAST: root}, mix, window=2, task_conditioning="protocol")
    hindsight = TrainingWindows({FAST: root}, mix, window=2)
    for i in range(len(protocol)):
        _, ei, t = protocol.locate(i)
        p, h = protocol[i]["task"], hindsight[i]["task"]
        if ei == 0:  # an instruction: always read, the goal never
            assert p["pad_mask_dict"] == {"image_primary": False, "language_instruction": True}
        else:  # a goal row: the goal recorded at reset, where hindsight takes a future frame
            assert p["pad_mask_dict"] == {"image_primary": True, "language_instruction": False}
            assert (p["image_primary"] == 200).all()
            assert t <= int(h["image_primary"][0, 0, 0]) < 8
    with pytest.raises(ValueError, match="task_conditioning must be one of"):
        TrainingWindows({FAST: root}, mix, task_conditioning="oracle")


def test_proprio_is_normalised_and_batches_collate(two_datasets):
    w = TrainingWindows(two_datasets, Mixture("test", {FAST: 0.5, "aloha_sim": 0.5}))
    i = next(i for i in range(len(w)) if w.locate(i)[::2] == (1, 20))
    p = w[i]["observation"]["proprio_bimanual"]
    assert abs(float(p[-1, 0])) < 3.0 and p.dtype == np.float32
    batch = collate_windows([w[0], w[i]])
    assert batch["observation"]["image_primary"].shape == (2, 5, 8, 8, 3)
    assert batch["task"]["language_instruction"] == ["do it", "do it"]
    assert batch["action"].shape == (2, 5, 100, 14)


# ----- recordings --------------------------------------------------------------------------------
def _rerun(*args: str) -> subprocess.CompletedProcess:
    exe = Path(sys.executable).with_name("rerun")
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120)


def test_view_writes_a_rerun_recording_of_the_episode(tmp_path):
    root = _hand_built(tmp_path / "a", FAST, [5, 6])
    out = view_episode(root, 1, tmp_path / "ep.rrd")
    assert _rerun("rrd", "verify", str(out)).returncode == 0
    printed = _rerun("rrd", "print", "--verbose", str(out)).stdout
    for entity in ("/obs/image_primary", "/action", "/task/language_instruction"):
        assert entity in printed
    with pytest.raises(DatasetError, match="no episode 7"):
        view_episode(root, 7, tmp_path / "x.rrd")


def test_generators_draw_the_stand_in_arms_instruction_per_seed(tmp_path):
    m = generate(GenerateConfig("kuka_sim", 6, image_size=16, shard_episodes=6), tmp_path / "k")
    assert m["env_kwargs"] == {"CrossFormer/Kuka-PickPlace-v0": {"random_task": True}}
    with open_shard(tmp_path / "k" / shard_name(0)) as f:
        instructions = {g.attrs["language_instruction"] for g in f["data"].values()}
    assert len(instructions) > 1 and all(i.endswith("in the bin") for i in instructions)


def test_scaled_mixture_multiplies_the_named_weights_and_keeps_the_rest():
    paper = get_mixture("crossformer_paper").weights
    scaled = get_mixture("scaled:widowx_sim=3,franka_sim=3").weights
    assert set(scaled) == set(paper)
    assert sum(scaled.values()) == pytest.approx(1.0)
    assert scaled["widowx_sim"] / scaled["aloha_sim"] == pytest.approx(
        3 * paper["widowx_sim"] / paper["aloha_sim"]
    )
    assert scaled["locobot_sim"] / scaled["go1_sim"] == pytest.approx(
        paper["locobot_sim"] / paper["go1_sim"]
    )
    for bad, match in [
        ("scaled:bogus=2", "is not <dataset>=<factor>"),
        ("scaled:widowx_sim", "is not <dataset>=<factor>"),
        ("scaled:widowx_sim=0", "must be a positive number"),
        ("scaled:widowx_sim=x", "must be a positive number"),
        ("scaled:widowx_sim=nan", "must be a positive number"),
    ]:
        with pytest.raises(ValueError, match=match):
            get_mixture(bad)

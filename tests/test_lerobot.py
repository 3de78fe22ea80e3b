"""LeRobot dataset v3 out and back in: the export read back with pyarrow, Hugging Face `datasets`
and PyAV against the HDF5 source (every action and vector exactly, video frames within the
codec's tolerance), the import through `train --data`, and the errors on bad input."""

from __future__ import annotations

import json
import shutil

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")
av = pytest.importorskip("av")
datasets = pytest.importorskip("datasets")

from crossformer_bench import cli  # noqa: E402
from crossformer_bench.data.format import DatasetError, dataset_roots, read_manifest  # noqa: E402
from crossformer_bench.data.generate import GenerateConfig, generate  # noqa: E402
from crossformer_bench.data.lerobot import (  # noqa: E402
    ExportConfig,
    LeRobotError,
    export_data,
    export_lerobot,
    import_lerobot,
)
from crossformer_bench.data.mixture import get_mixture  # noqa: E402
from crossformer_bench.data.windows import TrainingWindows  # noqa: E402

# Video is lossy: the mean absolute error of a camera's decoded frames against the source, on
# uint8, at the tests' 32 px (AV1 at LeRobot's crf 30 measured 1.5 to 5.4 here; 64 px data about
# 3.6), and of any single frame.
VIDEO_MAE = 8.0
FRAME_MAE = 14.0
# LeRobot's tolerance between a frame's timestamp and the one it asks for (LeRobotDataset).
TOLERANCE_S = 1e-4
SIZE = 32
runner = CliRunner()


def _run(*args):
    return runner.invoke(cli.app, [str(a) for a in args], env={"COLUMNS": "200"})


@pytest.fixture(scope="module", autouse=True)
def cache(tmp_path_factory):
    """Imports convert into a temp cache, never the user's."""
    with pytest.MonkeyPatch.context() as mp:
        path = tmp_path_factory.mktemp("cache")
        mp.setenv("CROSSFORMER_BENCH_CACHE", str(path))
        yield path


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """A tiny mixture folder: 3 WidowX episodes (one with a goal image) and 2 ALOHA ones."""
    root = tmp_path_factory.mktemp("src")
    generate(GenerateConfig("widowx_sim", 3, image_size=SIZE), root / "widowx_sim")
    generate(GenerateConfig("aloha_sim", 2, image_size=SIZE), root / "aloha_sim")
    return root


@pytest.fixture(scope="module")
def exported(source, tmp_path_factory):
    out = tmp_path_factory.mktemp("export") / "lerobot"
    export_data(source, out, config=ExportConfig(encoder_threads=1))
    return out


def _episodes(root):
    """The source's episodes in order: (attrs, {path: array}) read with h5py alone."""
    out = []
    for shard in read_manifest(root)["shards"]:
        with h5py.File(root / shard["file"], "r") as f:
            for demo in sorted(f["data"], key=lambda d: int(d.split("_")[1])):
                g = f["data"][demo]
                arrays = {}
                g.visititems(
                    lambda n, o, a=arrays: (
                        a.__setitem__(n, o[()]) if isinstance(o, h5py.Dataset) else None
                    )
                )
                out.append(({k: v for k, v in g.attrs.items()}, arrays))
    return out


def _meta(folder):
    info = json.loads((folder / "meta/info.json").read_text())
    episodes = pq.read_table(folder / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    return info, sorted(episodes, key=lambda r: r["episode_index"])


def test_the_layout_and_info_json_are_lerobot_v3s(source, exported):
    record = json.loads((exported / "mixture.json").read_text())
    assert record["weights"] == pytest.approx(
        dict(get_mixture("crossformer_paper").restricted(["widowx_sim", "aloha_sim"]).weights)
    )
    for name, robot, fps, cameras in (
        ("widowx_sim", "WidowX", 5, ["image_primary"]),
        ("aloha_sim", "ALOHA", 20, ["image_high", "image_left_wrist", "image_right_wrist"]),
    ):
        folder = exported / name
        manifest = read_manifest(source / name)
        info, episodes = _meta(folder)
        assert info["codebase_version"] == "v3.0"
        assert info["robot_type"] == robot and info["fps"] == fps
        assert info["total_episodes"] == manifest["episodes"] == len(episodes)
        assert info["total_frames"] == manifest["frames"]
        assert info["splits"] == {"train": f"0:{manifest['episodes']}"}
        assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
        assert info["video_path"] == (
            "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
        )
        assert (info["chunks_size"], info["data_files_size_in_mb"]) == (1000, 100)
        assert info["video_files_size_in_mb"] == 200
        features = info["features"]
        for key in ("timestamp", "frame_index", "episode_index", "index", "task_index"):
            assert features[key]["shape"] == [1]
        head_dim = 7 if name == "widowx_sim" else 14
        assert features["action"] == {
            "dtype": "float32",
            "shape": [head_dim],
            "names": features["action"]["names"],
        }
        assert len(features["action"]["names"]) == head_dim
        assert ("observation.state" in features) == (name == "aloha_sim")
        for cam in cameras:
            ft = features[f"observation.images.{cam}"]
            assert ft["dtype"] == "video" and ft["shape"] == [SIZE, SIZE, 3]
            assert ft["names"] == ["height", "width", "channels"]
            assert ft["info"]["video.codec"] == "av1"
            assert ft["info"]["video.pix_fmt"] == "yuv420p"
            assert (folder / f"videos/observation.images.{cam}/chunk-000/file-000.mp4").is_file()
        assert (folder / "data/chunk-000/file-000.parquet").is_file()
        stats = json.loads((folder / "meta/stats.json").read_text())
        for key in ("min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"):
            assert key in stats["action"]
        assert np.asarray(stats[f"observation.images.{cameras[0]}"]["mean"]).shape == (3, 1, 1)
        assert stats["action"]["count"] == [manifest["frames"]]
        row = episodes[0]
        for key in ("tasks", "length", "dataset_from_index", "dataset_to_index"):
            assert key in row
        for key in ("data/chunk_index", "data/file_index", "meta/episodes/chunk_index"):
            assert row[key] == 0
        video = f"videos/observation.images.{cameras[0]}"
        assert row[f"{video}/from_timestamp"] == 0.0
        assert "stats/action/mean" in row
    assert "task.images.image_primary" in _meta(exported / "widowx_sim")[0]["features"]


@pytest.mark.parametrize("name", ["widowx_sim", "aloha_sim"])
def test_every_action_and_state_reads_back_exactly_with_pyarrow_and_datasets(
    source, exported, name, tmp_path
):
    folder = exported / name
    info, episodes = _meta(folder)
    files = str(folder / "data/chunk-000/file-000.parquet")
    table = pq.read_table(files)
    hf = datasets.load_dataset("parquet", data_files=files, split="train", cache_dir=tmp_path)
    hf = hf.with_format("numpy")
    assert hf.features["action"].length == info["features"]["action"]["shape"][0]
    tasks = pq.read_table(folder / "meta/tasks.parquet").to_pandas()
    task_of = {int(i): text for text, i in zip(tasks.index, tasks["task_index"], strict=True)}
    actions = np.stack(table["action"].to_pylist()).astype(np.float32)
    assert np.array_equal(np.asarray(hf["action"]), actions)
    assert table["index"].to_pylist() == list(range(len(table)))
    for e, (attrs, arrays) in enumerate(_episodes(source / name)):
        row = episodes[e]
        lo, hi = row["dataset_from_index"], row["dataset_to_index"]
        assert hi - lo == row["length"] == len(arrays["actions"])
        assert np.array_equal(actions[lo:hi], arrays["actions"])
        assert table["episode_index"].to_pylist()[lo:hi] == [e] * (hi - lo)
        assert table["frame_index"].to_pylist()[lo:hi] == list(range(hi - lo))
        stamps = np.asarray(table["timestamp"].to_pylist()[lo:hi])
        assert np.allclose(stamps, np.arange(hi - lo) / info["fps"])
        assert np.array_equal(np.asarray(hf["next.reward"][lo:hi]), arrays["rewards"])
        if name == "aloha_sim":
            state = np.asarray(hf["observation.state"][lo:hi])
            assert np.array_equal(state, arrays["obs/proprio_bimanual"])
            assert np.array_equal(
                np.asarray(hf["info.left_tcp_pos"][lo:hi]), arrays["info/left_tcp_pos"]
            )
        instruction = attrs["language_instruction"]
        assert {task_of[i] for i in table["task_index"].to_pylist()[lo:hi]} == {instruction}
        assert row["tasks"] == [instruction]
        assert row["attrs/seed"] == attrs["seed"] and row["attrs/env_id"] == attrs["env_id"]


@pytest.mark.parametrize("name", ["widowx_sim", "aloha_sim"])
def test_video_frames_match_the_source_within_the_codecs_tolerance(source, exported, name):
    folder = exported / name
    info, episodes = _meta(folder)
    keys = [k for k, ft in info["features"].items() if ft["dtype"] == "video"]
    source_episodes = _episodes(source / name)
    for key in keys:
        with av.open(str(folder / f"videos/{key}/chunk-000/file-000.mp4")) as f:
            decoded = [(fr.time, fr.to_ndarray(format="rgb24")) for fr in f.decode(video=0)]
        assert len(decoded) == info["total_frames"]
        times = np.array([t for t, _ in decoded])
        frames = np.stack([im for _, im in decoded])
        errors = []
        for e, (_, arrays) in enumerate(source_episodes):
            row = episodes[e]
            start = row[f"videos/{key}/from_timestamp"]
            n = row["length"]
            # LeRobot asks for from_timestamp + timestamp; the frame it finds must lie within
            # its tolerance.
            wanted = start + np.arange(n) / info["fps"]
            found = np.abs(times[None, :] - wanted[:, None]).argmin(1)
            assert np.abs(times[found] - wanted).max() < TOLERANCE_S
            assert row[f"videos/{key}/to_timestamp"] == pytest.approx(start + n / info["fps"])
            group, view = key.split(".images.")
            if group == "task":
                if view not in {k.split("/", 1)[1] for k in arrays if k.startswith("task/")}:
                    continue
                truth = np.broadcast_to(arrays[f"task/{view}"], (n, SIZE, SIZE, 3))
            else:
                truth = arrays[f"obs/{view}"]
            diff = np.abs(frames[found].astype(int) - truth.astype(int))
            assert diff.reshape(n, -1).mean(1).max() < FRAME_MAE, (key, e)
            errors.append(diff.mean())
        assert errors and np.mean(errors) < VIDEO_MAE, (key, errors)


def test_images_as_parquet_are_lossless_and_decode_through_datasets(source, tmp_path):
    out = tmp_path / "png"
    export_lerobot(source / "widowx_sim", out, ExportConfig(images="parquet"))
    info, episodes = _meta(out)
    assert info["features"]["observation.images.image_primary"]["dtype"] == "image"
    assert info["video_path"] is None and not (out / "videos").exists()
    files = str(out / "data/chunk-000/file-000.parquet")
    hf = datasets.load_dataset("parquet", data_files=files, split="train", cache_dir=tmp_path)
    assert isinstance(hf.features["observation.images.image_primary"], datasets.Image)
    for e, (_, arrays) in enumerate(_episodes(source / "widowx_sim")):
        lo, hi = episodes[e]["dataset_from_index"], episodes[e]["dataset_to_index"]
        images = np.stack([np.asarray(im) for im in hf[lo:hi]["observation.images.image_primary"]])
        assert np.array_equal(images, arrays["obs/image_primary"])
    root = import_lerobot(out)
    a, b = _episodes(source / "widowx_sim"), _episodes(root)
    for (_, x), (_, y) in zip(a, b, strict=True):
        assert np.array_equal(x["obs/image_primary"], y["obs/image_primary"])


def test_files_roll_over_at_their_size_limits_and_read_back(source, tmp_path):
    """With tiny limits every episode starts a new data and video file, as LeRobot rolls over
    at 100 and 200 MB; the episodes metadata points at each and the import follows."""
    out = tmp_path / "rolled"
    tiny = ExportConfig(data_files_size_in_mb=1e-6, video_files_size_in_mb=1e-6, chunks_size=2)
    export_lerobot(source / "aloha_sim", out, tiny)
    _, episodes = _meta(out)
    assert [(r["data/chunk_index"], r["data/file_index"]) for r in episodes] == [(0, 0), (0, 1)]
    key = "videos/observation.images.image_high"
    assert [(r[f"{key}/file_index"], r[f"{key}/from_timestamp"]) for r in episodes] == [
        (0, 0.0),
        (1, 0.0),
    ]
    assert (out / "data/chunk-000/file-001.parquet").is_file()
    a, b = _episodes(source / "aloha_sim"), _episodes(import_lerobot(out))
    for (_, x), (_, y) in zip(a, b, strict=True):
        assert np.array_equal(x["actions"], y["actions"])
        assert np.abs(x["obs/image_high"].astype(int) - y["obs/image_high"]).mean() < VIDEO_MAE


def test_the_import_restores_the_hdf5_dataset_and_its_split(source, exported):
    roots = dataset_roots(exported)
    assert sorted(roots) == ["aloha_sim", "widowx_sim"]
    for name, root in roots.items():
        a, b = _episodes(source / name), _episodes(root)
        assert len(a) == len(b)
        for (attrs_a, x), (attrs_b, y) in zip(a, b, strict=True):
            assert {k: np.asarray(v).tolist() for k, v in attrs_a.items()} == {
                k: np.asarray(v).tolist() for k, v in attrs_b.items()
            }
            assert sorted(x) == sorted(y)  # the same keys: a goal image only where there was one
            for key, value in x.items():
                if value.dtype == np.uint8:
                    assert y[key].shape == value.shape
                    assert np.abs(y[key].astype(int) - value.astype(int)).mean() < VIDEO_MAE
                else:
                    assert y[key].dtype == value.dtype and np.array_equal(y[key], value), key
        assert json.loads((root / "stats.json").read_text()) == json.loads(
            (source / name / "stats.json").read_text()
        )
    mix = get_mixture("crossformer_paper").restricted(list(roots))
    for split in ("train", "val"):
        here = TrainingWindows({n: source / n for n in roots}, mix, window=2, split=split)
        back = TrainingWindows(roots, mix, window=2, split=split)
        assert len(here) == len(back)
        for i in range(0, len(here), 7):
            assert np.array_equal(here[i]["action"], back[i]["action"])
    mtime = (roots["widowx_sim"] / "manifest.json").stat().st_mtime_ns
    assert dataset_roots(exported)["widowx_sim"] == roots["widowx_sim"]  # converted once
    assert (roots["widowx_sim"] / "manifest.json").stat().st_mtime_ns == mtime


def test_train_data_takes_a_lerobot_export_and_trains(exported, tmp_path):
    result = _run(
        "train", "--data", exported, "--out", tmp_path / "run", "--config", "tiny",
        "--set", "image_size=32", "--steps", 2, "--batch-size", 2, "--warmup", 1,
        "--val-every", 2, "--workers", 0, "--device", "cpu",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert (tmp_path / "run/best/model.safetensors").exists()
    run = json.loads((tmp_path / "run/run.json").read_text())
    assert run["identity"]["data"] == str(exported)


def test_a_foreign_lerobot_dataset_maps_by_feature_names(source, tmp_path):
    """A LeRobot ALOHA dataset as other tools name it: robot_type "aloha", cameras cam_high and
    cam_left_wrist/cam_right_wrist, no attributes of ours."""
    out = tmp_path / "foreign"
    export_lerobot(source / "aloha_sim", out, ExportConfig(images="parquet"))
    info = json.loads((out / "meta/info.json").read_text())
    del info["crossformer_bench"]
    info["robot_type"] = "aloha"
    renames = {f"observation.images.image_{v}": f"observation.images.cam_{v}" for v in
               ("high", "left_wrist", "right_wrist")}  # fmt: skip
    info["features"] = {renames.get(k, k): v for k, v in info["features"].items()}
    (out / "meta/info.json").write_text(json.dumps(info))
    data = out / "data/chunk-000/file-000.parquet"
    table = pq.read_table(data)
    pq.write_table(table.rename_columns([renames.get(c, c) for c in table.column_names]), data)
    path = out / "meta/episodes/chunk-000/file-000.parquet"
    episodes = pq.read_table(path)
    pq.write_table(episodes.select([c for c in episodes.column_names if "attrs/" not in c]), path)
    root = import_lerobot(out)
    for (attrs, x), (back, y) in zip(_episodes(source / "aloha_sim"), _episodes(root), strict=True):
        assert back["language_instruction"] == attrs["language_instruction"]
        assert back["embodiment"] == "ALOHA"
        for key in ("actions", "obs/proprio_bimanual", "obs/image_high", "obs/image_left_wrist"):
            assert np.array_equal(x[key], y[key]), key


def _copy(exported, tmp_path, name="widowx_sim"):
    folder = tmp_path / name
    shutil.copytree(exported / name, folder)
    return folder


def _edit_info(folder, **changes):
    info = json.loads((folder / "meta/info.json").read_text())
    info.pop("crossformer_bench", None)
    info.update(changes)
    (folder / "meta/info.json").write_text(json.dumps(info))


def test_a_dataset_of_an_unknown_robot_or_shape_says_so(exported, tmp_path, cache):
    folder = _copy(exported, tmp_path)
    _edit_info(folder, robot_type="koch")
    with pytest.raises(LeRobotError, match=r"robot_type 'koch' is no embodiment.*WidowX"):
        dataset_roots(folder)
    _edit_info(folder, robot_type="tello")
    with pytest.raises(LeRobotError, match="zero-shot"):
        import_lerobot(folder)
    _edit_info(folder, robot_type="aloha")
    with pytest.raises(
        LeRobotError, match="'action' has 7 entries; ALOHA's bimanual head takes 14"
    ):
        import_lerobot(folder)
    _edit_info(folder, codebase_version="v2.1")
    with pytest.raises(LeRobotError, match="only LeRobot dataset v3"):
        import_lerobot(folder)
    result = _run("train", "--data", folder, "--out", tmp_path / "run", "--config", "tiny")
    assert result.exit_code == 1
    assert "error:" in result.output and "v2.1" in result.output
    assert not (tmp_path / "run").exists()


def test_a_corrupt_lerobot_folder_names_the_file_and_leaves_no_cache(exported, tmp_path, cache):
    folder = _copy(exported, tmp_path)
    before = sorted(p.name for p in (cache / "lerobot").iterdir())
    data = folder / "data/chunk-000/file-000.parquet"
    data.write_bytes(data.read_bytes()[:200])
    with pytest.raises(LeRobotError, match=r"file-000\.parquet: not a readable Parquet file"):
        import_lerobot(folder)
    assert sorted(p.name for p in (cache / "lerobot").iterdir()) == before  # no partial copy
    shutil.copy(exported / "widowx_sim/data/chunk-000/file-000.parquet", data)
    video = folder / "videos/observation.images.image_primary/chunk-000/file-000.mp4"
    video.write_bytes(video.read_bytes()[: video.stat().st_size // 3])
    with pytest.raises(LeRobotError, match=r"file-000\.mp4"):
        import_lerobot(folder)
    (folder / "meta/info.json").write_text('{"codebase_version": "v3.0", "fps":')
    result = _run("train", "--data", folder, "--out", tmp_path / "run", "--config", "tiny")
    assert result.exit_code == 1
    assert "error:" in result.output and "info.json: not readable JSON" in result.output
    assert sorted(p.name for p in (cache / "lerobot").iterdir()) == before


def test_export_errors_are_clear_and_lose_nothing(source, exported, tmp_path):
    result = _run("export-data", source, "--out", tmp_path / "x", "--format", "hdf9")
    assert result.exit_code == 1
    assert (
        "error:" in result.output and "unknown format 'hdf9'; valid: lerobot, rlds" in result.output
    )
    assert not (tmp_path / "x").exists()
    kept = tmp_path / "kept"
    kept.mkdir()
    (kept / "notes.txt").write_text("mine")
    result = _run("export-data", source / "widowx_sim", "--out", kept)
    assert result.exit_code == 1 and "exists and is not empty" in result.output
    assert [p.name for p in kept.iterdir()] == ["notes.txt"]
    with pytest.raises(DatasetError, match="no dataset"):
        export_data(tmp_path, tmp_path / "y")
    with pytest.raises(DatasetError, match="keeps some envs' episodes only"):
        export_data(source, tmp_path / "t", mixture="task:CrossFormer/WidowX-SpoonOnCloth-v0")
    assert not (tmp_path / "t").exists()
    broken = tmp_path / "broken"
    shutil.copytree(source / "widowx_sim", broken)
    shard = broken / "shard_00000.hdf5"
    shard.write_bytes(shard.read_bytes()[:1000])
    with pytest.raises(DatasetError, match="checksum mismatch"):
        export_lerobot(broken, tmp_path / "z")
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
    result = _run("export-data", source / "widowx_sim", "--out", tmp_path / "ok", "--images",
                  "parquet")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "widowx_sim" in result.output and (tmp_path / "ok/meta/info.json").is_file()

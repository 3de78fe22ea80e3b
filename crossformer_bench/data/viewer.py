"""Rerun recordings (``.rrd``) of dataset episodes and of evaluation rollouts.

Each step is logged on the ``step`` timeline: every camera image, each action and proprio entry
as a scalar series, per-step diagnostics (robot pose, TCP). The language instruction is a text
document; a navigation episode also shows its map's nodes and the driven path from above. Open a
recording with ``rerun FILE.rrd``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from crossformer_bench.data.format import DatasetError, open_shard, read_manifest


class Recorder:
    """Writes one episode to an ``.rrd`` file, step by step."""

    def __init__(self, path: str | Path, name: str, language: str = "", attrs: dict | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec = rr.RecordingStream(application_id="crossformer_bench", recording_id=name)
        self.rec.save(str(self.path))
        text = f"# {name}\n\n{language or '(no language instruction)'}\n"
        text += "".join(f"\n- {k}: {v}" for k, v in (attrs or {}).items())
        self.rec.log(
            "task/language_instruction",
            rr.TextDocument(text, media_type="text/markdown"),
            static=True,
        )
        self._path2d: list[np.ndarray] = []

    def task_images(self, images: dict[str, np.ndarray]) -> None:
        for k, v in images.items():
            if v.ndim == 3:
                self.rec.log(f"task/{k}", rr.Image(v), static=True)

    def nav_map(self, poses: np.ndarray) -> None:
        """The topological map's nodes (x, y) and their chain, seen from above."""
        xy = np.asarray(poses)[:, :2]
        self.rec.log("map/nodes", rr.Points2D(xy, radii=0.08, colors=[80, 160, 255]), static=True)
        self.rec.log("map/graph", rr.LineStrips2D([xy], colors=[80, 160, 255]), static=True)

    def step(self, t: int, obs: dict[str, Any], action: np.ndarray | None, info: dict[str, Any]):
        self.rec.set_time("step", sequence=t)
        for k, v in obs.items():
            v = np.asarray(v)
            if v.dtype == np.uint8 and v.ndim == 3:
                self.rec.log(f"obs/{k}", rr.Image(v))
            elif v.ndim == 1:
                self.rec.log(f"obs/{k}", rr.Scalars(v.astype(np.float64)))
        if action is not None:
            self.rec.log("action", rr.Scalars(np.asarray(action, dtype=np.float64).ravel()))
        for k, v in info.items():
            if (
                not isinstance(v, int | float | np.ndarray | np.number)
                or np.asarray(v).dtype.kind not in "biuf"
            ):
                continue  # text, dicts (episode metrics) and the task are not series
            v = np.asarray(v, dtype=np.float64)
            if k == "pose":
                self._path2d.append(v[:2])
                self.rec.log(
                    "map/path", rr.LineStrips2D([np.asarray(self._path2d)], colors=[255, 120, 40])
                )
                self.rec.log(
                    "map/robot", rr.Points2D(v[:2][None], radii=0.15, colors=[255, 60, 40])
                )
            elif v.ndim <= 1:
                self.rec.log(f"info/{k}", rr.Scalars(np.atleast_1d(v)))

    def close(self) -> None:
        self.rec.flush()
        self.rec.disconnect()


def view_episode(root: str | Path, episode: int, out: str | Path) -> Path:
    """Write dataset episode ``demo_<episode>`` of the dataset in ``root`` to ``out`` (.rrd)."""
    root = Path(root)
    manifest = read_manifest(root)
    demo = f"demo_{episode}"
    for shard in manifest["shards"]:
        with open_shard(root / shard["file"]) as f:
            if demo not in f["data"]:
                continue
            g = f["data"][demo]
            attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in g.attrs.items()}
            rec = Recorder(
                out, f"{manifest['dataset']}/{demo}", attrs.get("language_instruction", ""), attrs
            )
            task = {k: g["task"][k][()] for k in g["task"]}
            if "map_poses" in task:
                rec.nav_map(task.pop("map_poses"))
            rec.task_images(task)
            obs = {k: g["obs"][k][()] for k in g["obs"]}
            info = {k: g["info"][k][()] for k in g["info"]}
            actions = g["actions"][()]
            for t in range(len(actions)):
                rec.step(
                    t,
                    {k: v[t] for k, v in obs.items()},
                    actions[t],
                    {k: v[t] for k, v in info.items()},
                )
            rec.close()
            return Path(out)
    total = manifest.get("episodes", "?")
    raise DatasetError(f"{root}: no episode {episode} (the dataset has {total} episodes, 0-based)")

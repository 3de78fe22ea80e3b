"""Render the first frames of the registered envs into the pictures of the README and the docs.

    MUJOCO_GL=egl .venv/bin/python docs/scripts/render_strip.py

Each env of ``spec.ENVS`` that is built is made, reset with seed 0 and its first frame rendered:

- ``docs/images/rows_strip.png``: the 13 rows of the paper's table side by side, labelled (what
  ``env.render()`` shows: the first camera, or the Go1's tracking view);
- ``docs/images/envs/<Embodiment>-<Task>.png``: per env, every image of its first observation
  (cameras and, for navigation, the subgoal image), the goal image of a goal-image task, and for
  ``env.render()``'s view where no camera gives it (navigation's chase view, the Go1), each
  captioned by its key.

Rendering is deterministic on one machine, so a rerun rewrites the same pictures.
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import font_manager  # noqa: E402
from PIL import Image, ImageDraw, ImageFont  # noqa: E402

import crossformer_bench  # noqa: E402, F401  (registers the envs)
from crossformer_bench.spec import ENVS, GOAL_IMAGE_NAV, IMAGE_KEYS, STEP_GOALS, paper_env_specs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
IMAGES = ROOT / "docs" / "images"
SEED = 0
FRAME = 96  # pixels a side: small PNGs, still recognisable
GAP = 4
FONT = ImageFont.truetype(font_manager.findfont("DejaVu Sans"), 11)
LINE = 13  # pixels a caption line


def slug(env_id: str) -> str:
    """``CrossFormer/WidowX-SpoonOnCloth-v0`` -> ``WidowX-SpoonOnCloth``."""
    return env_id.split("/", 1)[1].rsplit("-v", 1)[0]


def first_frames(env_id: str) -> tuple[np.ndarray, list[tuple[str, np.ndarray]]]:
    """The env's rendered first frame and every image of its first observation and task."""
    env = gym.make(env_id, image_size=FRAME, render_mode="rgb_array", render_size=FRAME)
    try:
        obs, info = env.reset(seed=SEED)
        rendered = env.render()
        views = [(k, obs[k]) for k in (*IMAGE_KEYS, GOAL_IMAGE_NAV) if k in obs]
        task = info.get("task", {})
        # A view whose goal travels in the observation (navigation's subgoal) is shown once.
        views += [(f"goal: {k}", task[k]) for k in IMAGE_KEYS if k in task and k not in STEP_GOALS]
        if not any(np.array_equal(rendered, v) for _, v in views):
            views.append(("render()", rendered))  # a view no camera gives (nav, Go1)
        return rendered, views
    finally:
        env.close()


def wrap(text: str, width: int = FRAME + GAP) -> list[str]:
    """``text`` in lines no wider than ``width`` pixels: broken at spaces, and a word that is
    still too wide after an underscore."""
    out = []
    for sep in (" ", "_"):
        lines, line = [], ""
        for piece in re.findall(rf"[^{sep}]+{sep}?", text):
            if line and FONT.getlength(line + piece) > width:
                lines.append(line.rstrip())
                line = ""
            line += piece
        out = [*lines, line.rstrip()]
        if all(FONT.getlength(x) <= width for x in out):
            break
    return out


def tile(frames: list[np.ndarray], captions: list[list[str]]) -> Image.Image:
    """Frames side by side, each with its caption lines below it (wrapped to the frame), on
    white."""
    captions = [[part for text in caption for part in wrap(text)] for caption in captions]
    lines = max(len(c) for c in captions)
    width = len(frames) * FRAME + (len(frames) + 1) * GAP
    height = FRAME + 2 * GAP + lines * LINE + GAP
    canvas = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(canvas)
    for i, (frame, caption) in enumerate(zip(frames, captions, strict=True)):
        x = GAP + i * (FRAME + GAP)
        canvas.paste(Image.fromarray(np.asarray(frame, dtype=np.uint8)), (x, GAP))
        for j, text in enumerate(caption):
            w = draw.textlength(text, font=FONT)
            draw.text((x + (FRAME - w) / 2, FRAME + 2 * GAP + j * LINE), text, "black", FONT)
    return canvas


def save(image: Image.Image, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    image.save(path, optimize=True)
    print(f"{path.relative_to(ROOT)}: {image.size[0]}x{image.size[1]}, {path.stat().st_size} B")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=IMAGES, help="folder for the pictures")
    args = parser.parse_args()
    paper = {s.id for s in paper_env_specs()}
    strip_frames, strip_captions = [], []
    for spec in ENVS.values():
        if not spec.registered:
            continue
        rendered, views = first_frames(spec.id)
        name = slug(spec.id)
        save(
            tile([v for _, v in views], [[k] for k, _ in views]),
            args.out / "envs" / f"{name}.png",
        )
        if spec.id in paper:
            strip_frames.append(rendered)
            strip_captions.append(name.split("-", 1))
    save(tile(strip_frames, strip_captions), args.out / "rows_strip.png")


if __name__ == "__main__":
    main()

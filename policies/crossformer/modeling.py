"""The CrossFormer model: tokenizers -> block-wise causal transformer -> readouts -> L1 heads.

The input is a batch in the training windows' layout (``crossformer_bench.data.windows``), with
the instruction already embedded (``task["language_embedding"]``, (B, 384)) and images as uint8
or floats in [0, 1]. ``forward`` returns ``(loss, metrics)``; ``predict`` the normalised action
chunks of the asked heads. Only the groups a batch uses are built unless ``all_groups`` pads the
context to every group, as the paper does (the per-head layout is the faster one on a CPU; see
``bench/train_speed.py``): both give the same outputs, since padded tokens are never attended to.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

from crossformer_bench import spec
from crossformer_bench.policies.crossformer.attention import TokenGroup, assemble
from crossformer_bench.policies.crossformer.configuration import (
    LANGUAGE_DIM,
    LANGUAGE_GROUP,
    PROPRIO_GROUPS,
    VIEWS,
    CrossFormerConfig,
    readout_group,
)
from crossformer_bench.policies.crossformer.tokenizers import (
    ImageTokenizer,
    ProprioTokenizer,
)
from crossformer_bench.policies.losses import HEAD_NAMES, batch_heads, masked_l1
from crossformer_bench.policies.torch_utils import layer_norm_mlp


class Block(nn.Module):
    """A pre-LayerNorm transformer block whose attention takes a (B, L, L) boolean mask."""

    def __init__(self, dim: int, heads: int, mlp_dim: int, dropout: float):
        super().__init__()
        self.heads = heads
        self.norm1 = nn.LayerNorm(dim)
        self.qkv = nn.Linear(dim, 3 * dim)
        self.out = nn.Linear(dim, dim)
        self.norm2 = nn.LayerNorm(dim)
        self.mlp = nn.Sequential(
            nn.Linear(dim, mlp_dim), nn.GELU(), nn.Dropout(dropout), nn.Linear(mlp_dim, dim)
        )
        self.drop = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        b, n, d = x.shape
        q, k, v = self.qkv(self.norm1(x)).view(b, n, 3, self.heads, d // self.heads).unbind(2)
        h = F.scaled_dot_product_attention(
            q.transpose(1, 2), k.transpose(1, 2), v.transpose(1, 2), attn_mask=mask[:, None]
        )
        x = x + self.drop(self.out(h.transpose(1, 2).reshape(b, n, d)))
        return x + self.drop(self.mlp(self.norm2(x)))


def action_head(c: CrossFormerConfig, head: str) -> nn.Module:
    """A readout token -> its action: linear, or an MLP where ``c.head_mlp`` is set."""
    n = spec.HEADS[head].action_dim
    if c.head_mlp:
        return layer_norm_mlp(c.token_dim, n, c.head_mlp, 2, c.dropout, nn.GELU)
    return nn.Linear(c.token_dim, n)


def image_floats(x: torch.Tensor) -> torch.Tensor:
    """(..., H, W, 3) uint8 or [0, 1] floats -> (..., 3, H, W) floats in [0, 1]."""
    x = x.float() / 255.0 if x.dtype == torch.uint8 else x.float()
    return x.movedim(-1, -3)


class CrossFormerModel(nn.Module):
    """The policy network for every embodiment; see the module docstring."""

    def __init__(self, config: CrossFormerConfig):
        super().__init__()
        self.config = c = config
        d, w = c.token_dim, c.window
        n_img = c.tokens_per_image
        # Only the views and proprio that an embodiment of the model's heads reads get a
        # tokenizer: a single-arm model carries no wrist, navigation or proprio weights.
        self.views, self.proprio_keys = spec.head_inputs(c.heads)
        encoders = {}
        for view in (VIEWS[k] for k in self.views):
            if view.encoder not in encoders:
                channels = 3 * c.stack_of(view.encoder) + (3 if view.goal else 0)
                encoders[view.encoder] = ImageTokenizer(
                    c.encoder, channels, d, LANGUAGE_DIM if view.film else None, n_img
                )
        self.image_encoders = nn.ModuleDict(encoders)
        self.proprio_tokenizers = nn.ModuleDict(
            {
                k: ProprioTokenizer(spec.PROPRIO_DIMS[k], d, c.proprio_hidden)
                for k in self.proprio_keys
            }
        )
        self.language_proj = nn.Linear(LANGUAGE_DIM, d)
        pos = {LANGUAGE_GROUP: nn.Parameter(torch.randn(1, d) * 0.02)}
        for key in self.views:
            pos[VIEWS[key].group] = nn.Parameter(torch.randn(w, n_img, d) * 0.02)
        for key in self.proprio_keys:
            pos[PROPRIO_GROUPS[key]] = nn.Parameter(
                torch.randn(w, spec.PROPRIO_DIMS[key], d) * 0.02
            )
        for head in c.heads:
            # A readout token is its learned (group, timestep, index) embedding, as in Octo.
            shape = (c.readouts_of(head), spec.HEADS[head].chunk, d)
            pos[readout_group(head)] = nn.Parameter(torch.randn(*shape) * 0.02)
        self.position = nn.ParameterDict(pos)
        self.blocks = nn.ModuleList(
            Block(d, c.attention_heads, c.mlp_dim, c.dropout) for _ in range(c.layers)
        )
        self.norm = nn.LayerNorm(d)
        self.action_heads = nn.ModuleDict({h: action_head(c, h) for h in c.heads})

    # -- tokens -------------------------------------------------------------------------------
    def active(self, batch: dict, all_groups: bool) -> tuple[list[str], list[str]]:
        """The observation keys and heads whose groups enter the context for ``batch``."""
        masks = batch["observation"]["pad_mask_dict"]
        keys = self.input_keys(batch)
        if all_groups:
            return keys, list(self.config.heads)
        heads = batch_heads(batch, tuple(self.config.heads), None)
        return [k for k in keys if bool(masks[k].any())], heads

    def input_keys(self, batch: dict) -> list[str]:
        """The batch's views and proprio that the model reads; one it has no tokenizer for is an
        error where it holds data (only padding of another head's embodiment may be there)."""
        obs, masks = batch["observation"], batch["observation"]["pad_mask_dict"]
        built = (*self.views, *self.proprio_keys)
        unread = [k for k in (*VIEWS, *PROPRIO_GROUPS) if k in obs and k not in built]
        if any(bool(masks[k].any()) for k in unread):
            raise ValueError(
                f"the batch holds {unread}, which no embodiment of the model's heads "
                f"{tuple(self.config.heads)} reads (the model has no tokenizer for them)"
            )
        return [k for k in built if k in obs]

    def tokenize(
        self, batch: dict, keys: list[str], heads: list[str]
    ) -> tuple[list[TokenGroup], list[TokenGroup]]:
        """The task groups and the per-timestep (observation, readout) groups of ``batch``."""
        obs, task = batch["observation"], batch["task"]
        lang = task["language_embedding"].float()
        lang_mask = task["pad_mask_dict"][spec.LANGUAGE_INSTRUCTION].bool()
        lang = lang * lang_mask[:, None]
        b, w = batch["observation"]["timestep_pad_mask"].shape
        step_mask = obs["timestep_pad_mask"].bool()
        position = {name: p[-w:] for name, p in self.position.items() if name != LANGUAGE_GROUP}
        tasks = [
            TokenGroup(
                LANGUAGE_GROUP,
                (self.language_proj(lang) + self.position[LANGUAGE_GROUP])[:, None],
                lang_mask,
            )
        ]
        steps = []
        for key in keys:
            mask = obs["pad_mask_dict"][key].bool() & step_mask
            if key in VIEWS:
                view = VIEWS[key]
                images = image_floats(obs[key])  # (B, W, 3, H, W)
                if view.goal:
                    present = task["pad_mask_dict"][key].float()[:, None, None, None]
                    goal = image_floats(task[key]) * present
                    goal = goal[:, None].expand(b, w, *goal.shape[1:])
                    images = torch.cat([images, goal], dim=2)
                cond = lang.repeat_interleave(w, dim=0) if view.film else None
                tokens = self.image_encoders[view.encoder](images.flatten(0, 1), cond)
                tokens = tokens.view(b, w, *tokens.shape[1:]) + position[view.group]
                steps.append(TokenGroup(view.group, tokens, mask))
            else:
                tokens = self.proprio_tokenizers[key](obs[key].float())
                steps.append(
                    TokenGroup(PROPRIO_GROUPS[key], tokens + position[PROPRIO_GROUPS[key]], mask)
                )
        for head in heads:
            group = readout_group(head)
            tokens = self.position[group].expand(b, -1, -1, -1)
            mask = torch.ones(tokens.shape[:2], dtype=torch.bool, device=lang.device)
            steps.append(TokenGroup(group, tokens, mask))
        return tasks, steps

    def transformer(
        self, tasks: list[TokenGroup], steps: list[TokenGroup]
    ) -> dict[str, torch.Tensor]:
        """Run the transformer; returns each per-timestep group's output tokens (B, W, n, d)."""
        x, layout = assemble(tasks, steps)
        for block in self.blocks:
            x = block(x, layout.mask)
        x = self.norm(x)
        return {g.name: torch.stack([x[:, s] for s in layout.slices[g.name]], dim=1) for g in steps}

    # -- actions and loss ---------------------------------------------------------------------
    def predict(
        self, batch: dict, heads: list[str] | None = None, all_groups: bool = False
    ) -> dict[str, torch.Tensor]:
        """Normalised action chunks (B, k, chunk, action_dim) for each head of ``heads`` (default:
        the heads in the batch's ``head_mask``), at the last ``k = config.readouts_of(head)``
        timesteps of the window."""
        keys, present = self.active(batch, all_groups)
        heads = present if heads is None else heads
        batch = self.frames(batch, keys, heads)
        out = self.transformer(*self.tokenize(batch, keys, heads))
        return {h: self.action_heads[h](out[readout_group(h)]) for h in heads}

    def frames(self, batch: dict, keys: list[str], heads: list[str]) -> dict:
        """``batch`` as the tokenizers read it: the views of ``keys`` with their frames stacked
        (``config.stack``), cut to the longest window of ``heads``."""
        batch = stack_frames(
            batch, {k: self.config.stack_of(VIEWS[k].encoder) for k in keys if k in VIEWS}
        )
        return last_steps(batch, max(self.config.window_of(h) for h in heads))

    def forward(self, batch: dict, all_groups: bool = False) -> tuple[torch.Tensor, dict]:
        """The masked L1 loss (``policies.losses``), each head's weighted by its share of the
        batch, and metrics."""
        return masked_l1(self.predict(batch, all_groups=all_groups), batch)


def stack_frames(batch: dict, stacks: dict[str, int]) -> dict:
    """``batch`` with each view of ``stacks`` holding, at every timestep, that frame and the
    ``k - 1`` before it on the channels, oldest first (before the window's start, its first
    frame again, as the windows pad it); the same batch where no view stacks."""
    stacks = {key: k for key, k in stacks.items() if k > 1}
    if not stacks:
        return batch
    obs = dict(batch["observation"])
    for key, k in stacks.items():
        frames = obs[key]  # (B, W, H, W, 3)
        w = frames.shape[1]
        steps = torch.arange(w, device=frames.device)
        past = [frames[:, (steps - j).clamp(min=0)] for j in reversed(range(k))]
        obs[key] = torch.cat(past, dim=-1)
    return {**batch, "observation": obs}


def last_steps(batch: dict, k: int) -> dict:
    """``batch`` with its observation (and actions) cut to the window's last ``k`` timesteps;
    the task is per episode and stays. The same batch where it has ``k`` timesteps or fewer."""
    obs = batch["observation"]
    if obs["timestep_pad_mask"].shape[1] <= k:
        return batch
    cut = {key: v[:, -k:] for key, v in obs.items() if key != "pad_mask_dict"}
    cut["pad_mask_dict"] = {key: v[:, -k:] for key, v in obs["pad_mask_dict"].items()}
    out = {**batch, "observation": cut}
    for key in ("action", "action_pad_mask"):
        if key in batch:
            out[key] = batch[key][:, -k:]
    return out


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())


def example_batch(
    config: CrossFormerConfig, embodiment: str, batch_size: int = 1, seed: int = 0
) -> dict:
    """A random batch in the windows' layout for one embodiment (its views, proprio and head),
    for benchmarks and tests."""
    g = torch.Generator().manual_seed(seed)
    emb = spec.EMBODIMENTS[embodiment]
    b, w, s = batch_size, config.window, config.image_size
    obs: dict = {"timestep_pad_mask": torch.ones(b, w, dtype=torch.bool), "pad_mask_dict": {}}
    task: dict = {"pad_mask_dict": {}}
    for key in emb.cameras:
        obs[key] = torch.randint(0, 256, (b, w, s, s, 3), generator=g, dtype=torch.uint8)
        obs["pad_mask_dict"][key] = torch.ones(b, w, dtype=torch.bool)
        task[key] = torch.randint(0, 256, (b, s, s, 3), generator=g, dtype=torch.uint8)
        task["pad_mask_dict"][key] = torch.ones(b, dtype=torch.bool)
    if emb.proprio:
        obs[emb.proprio] = torch.randn(b, w, spec.PROPRIO_DIMS[emb.proprio], generator=g)
        obs["pad_mask_dict"][emb.proprio] = torch.ones(b, w, dtype=torch.bool)
    task["language_embedding"] = torch.randn(b, LANGUAGE_DIM, generator=g)
    task["pad_mask_dict"][spec.LANGUAGE_INSTRUCTION] = torch.ones(b, dtype=torch.bool)
    head = spec.HEADS[emb.head]
    return {
        "observation": obs,
        "task": task,
        "action": torch.randn(b, w, head.chunk, head.action_dim, generator=g),
        "action_pad_mask": torch.ones(b, w, head.chunk, head.action_dim, dtype=torch.bool),
        "head_mask": torch.tensor([[h == emb.head for h in HEAD_NAMES]] * b),
    }

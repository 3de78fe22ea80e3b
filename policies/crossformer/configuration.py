"""The CrossFormer policy's typed config and its named sizes (``paper``, ``cpu``, ``tiny``).

A config fixes the architecture (encoders, transformer, token groups) and how each head's chunks
are executed; the training hyperparameters live in ``crossformer_bench.training.TrainConfig``.
Configs are frozen and validated in ``__post_init__`` with messages that name the field.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from types import MappingProxyType
from typing import Any, ClassVar

from crossformer_bench import spec
from crossformer_bench.policies.config_checks import PolicyConfig, execution_field


# The observation views and the image encoder each one goes through (the paper's four encoders:
# workspace, egocentric navigation, left and right wrist). Views of one type share weights across
# embodiments: ``image_primary`` (single arms) and ``image_high`` (ALOHA) are both workspace
# views. ``film``: FiLM-conditioned on the language embedding; ``goal``: the task's goal image
# is stacked on the observation's channels.
@dataclass(frozen=True)
class ViewSpec:
    key: str
    group: str
    encoder: str
    film: bool
    goal: bool


VIEWS: MappingProxyType[str, ViewSpec] = MappingProxyType(
    {
        v.key: v
        for v in (
            ViewSpec(spec.IMAGE_PRIMARY, "obs_primary", "workspace", True, True),
            ViewSpec(spec.IMAGE_HIGH, "obs_high", "workspace", True, True),
            ViewSpec(spec.IMAGE_NAV, "obs_nav", "nav", False, True),
            ViewSpec(spec.IMAGE_LEFT_WRIST, "obs_left_wrist", "left_wrist", True, False),
            ViewSpec(spec.IMAGE_RIGHT_WRIST, "obs_right_wrist", "right_wrist", True, False),
        )
    }
)
PROPRIO_GROUPS = MappingProxyType({k: f"obs_{k}" for k in spec.PROPRIO_DIMS})
LANGUAGE_GROUP = "task_language"
LANGUAGE_DIM = 384  # all-MiniLM-L6-v2


def readout_group(head: str) -> str:
    return f"readout_{head}"


# How each head's chunks run at evaluation (``ChunkExecutor``): receding horizon executing the
# first ``execute`` actions of each chunk, or ACT-style temporal ensembling (bimanual, chunk 100).
DEFAULT_EXECUTION = MappingProxyType(
    {
        "single_arm": {"mode": "receding", "execute": 4},
        "nav": {"mode": "receding", "execute": 1},
        "bimanual": {"mode": "ensemble", "execute": None},
        "quadruped": {"mode": "receding", "execute": 1},
    }
)


# How an image's feature map becomes tokens. ``grid``: a token per cell of the map, as the paper's
# ResNet tokens. ``projected``: the map, reduced to ``projected_channels`` by a 1x1 conv, is
# flattened and linearly projected to as many tokens, so every token sees the whole layout. With
# ``grid`` a readout's attention starts out as a mean over cells and must learn where to look
# before it can tell where the object is relative to the gripper: fitting 20 WidowX episodes
# for 600 steps (``bench/image_tokens.py``), the TCP's motion reached R^2 0.11 with grid tokens
# and 0.60 with projected ones.
IMAGE_TOKENS = ("grid", "projected")

# The encoder's body. ``resnet``: the paper's (a stem, stages of residual blocks, GroupNorm after
# every convolution, FiLM after each block). ``plain``: the conv BC's, one stride-2 3x3
# convolution a stage (GroupNorm, FiLM, ReLU) and no stem: half the convolutions, and every
# stage halves the map (docs/LEARNERS.md, "Ablations").
ENCODER_KINDS = ("resnet", "plain")


@dataclass(frozen=True)
class EncoderConfig:
    """A ResNet-style conv image encoder: a stem, then stages of residual blocks, then tokens.

    ``bottleneck`` blocks expand each stage's width 4x (ResNet-26/50 style); basic blocks keep it.
    The output feature map (image_size / stride) becomes (image_size / stride)^2 tokens as
    ``tokens`` says (``IMAGE_TOKENS``).
    """

    widths: tuple[int, ...] = (32, 64, 128)
    blocks: tuple[int, ...] = (1, 1, 1)
    bottleneck: bool = False
    stem_width: int = 32
    stem_kernel: int = 3
    stem_pool: bool = True
    groups: int = 8  # GroupNorm groups
    tokens: str = "grid"
    projected_channels: int = 16
    kind: str = "resnet"

    # Fields added after checkpoints were shipped, and the value those checkpoints were built with.
    ADDED: ClassVar[dict[str, Any]] = {
        "tokens": "grid",
        "projected_channels": 16,
        "kind": "resnet",
    }

    def __post_init__(self):
        for name in ("widths", "blocks"):  # ``--set encoder.widths=[32,64]`` reads a JSON list
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if len(self.widths) != len(self.blocks) or not self.widths:
            raise ValueError(
                f"EncoderConfig: widths {self.widths} and blocks {self.blocks} must be non-empty "
                "and of equal length"
            )
        for w in (self.stem_width, *self.widths):
            if w % self.groups:
                raise ValueError(
                    f"EncoderConfig: width {w} is not divisible by groups {self.groups}"
                )
        if self.kind not in ENCODER_KINDS:
            raise ValueError(f"EncoderConfig.kind = {self.kind!r}: one of {ENCODER_KINDS}")
        if self.tokens not in IMAGE_TOKENS:
            raise ValueError(f"EncoderConfig.tokens = {self.tokens!r}: one of {IMAGE_TOKENS}")
        if not isinstance(self.projected_channels, int) or self.projected_channels < 1:
            raise ValueError(
                f"EncoderConfig.projected_channels = {self.projected_channels!r}: must be >= 1"
            )

    @property
    def stride(self) -> int:
        """Total downsampling: ``resnet``: the stem's stride 2 (x2 with the pool), then 2 per
        later stage; ``plain``: 2 per stage."""
        if self.kind == "plain":
            return 2 ** len(self.widths)
        return 2 * (2 if self.stem_pool else 1) * 2 ** (len(self.widths) - 1)

    def cells(self, image_size: int) -> int:
        """How many cells (and so tokens) the feature map of an ``image_size`` image has."""
        return (image_size // self.stride) ** 2

    @property
    def out_channels(self) -> int:
        return self.widths[-1] * (4 if self.bottleneck and self.kind == "resnet" else 1)

    def to_dict(self) -> dict[str, Any]:
        return {**asdict(self), "widths": list(self.widths), "blocks": list(self.blocks)}

    @classmethod
    def from_dict(cls, d: Any, owner: str) -> EncoderConfig:
        """Rebuild an encoder config (``owner`` names the model config holding it); a field
        added since (``ADDED``) takes the value older checkpoints were built with."""
        names = {f.name for f in fields(cls)}
        if isinstance(d, dict):
            d = {**{k: v for k, v in cls.ADDED.items() if k not in d}, **d}
        if not isinstance(d, dict) or set(d) != names:
            raise ValueError(f"{owner} config: encoder must have exactly {sorted(names)}")
        return cls(**{**d, "widths": tuple(d["widths"]), "blocks": tuple(d["blocks"])})


# The encoder of every policy's ``tiny`` config (tests): builds and steps in milliseconds.
TINY_ENCODER = EncoderConfig(widths=(8, 16), blocks=(1, 1), stem_width=8, groups=4)


@dataclass(frozen=True)
class CrossFormerConfig(PolicyConfig):
    """The architecture: image size and window, encoders, transformer, heads and their execution.

    ``proprio_hidden`` is the hidden width of each proprio scalar's own tokenizer MLP (0: a
    linear map per scalar). ``heads`` lists the action heads (``spec.HEADS`` names) the model
    has readouts for.
    ``readout_steps`` gives a head readouts at only its last k timesteps (default: every
    timestep, as the paper; the CPU config keeps ALOHA's 100 readouts at the last step, which
    halves its context). ``head_window`` gives a head's batches only the last k timesteps of
    the ``window`` (default: all of it): the paper's 5 frames are what navigation needs, and the
    arms pay for them in encoder passes and context. ``stack`` gives an image encoder
    (``VIEWS``' encoder names) the last k frames of each timestep stacked on its channels, so a
    head with a window of 1 still sees motion at one encoder pass a sample (the conv BC's
    history); its timesteps stay the paper's token groups. ``head_mlp`` > 0 maps each readout
    token to its action through an MLP of two hidden layers that wide (the conv BC's head;
    0: a linear map, as the paper's L1 heads). ``execution`` maps each head to
    ``ChunkExecutor`` arguments.
    """

    WHAT = "CrossFormer"
    NESTED = {"encoder": EncoderConfig}
    SIZES = ("image_size", "window", "token_dim", "layers", "attention_heads", "mlp_dim")
    ATTENTION = "token_dim"

    name: str = "cpu"
    image_size: int = 64
    window: int = 5
    token_dim: int = 128
    layers: int = 4
    attention_heads: int = 4
    mlp_dim: int = 512
    dropout: float = 0.0
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    proprio_hidden: int = 32
    heads: tuple[str, ...] = tuple(spec.HEADS)
    readout_steps: dict[str, int] = field(default_factory=dict)
    head_window: dict[str, int] = field(default_factory=dict)
    stack: dict[str, int] = field(default_factory=dict)
    head_mlp: int = 0
    execution: dict[str, dict[str, Any]] = execution_field(DEFAULT_EXECUTION)

    def __post_init__(self):
        super().__post_init__()
        for name in ("proprio_hidden", "head_mlp"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 0:
                self.invalid(name, "must be an integer >= 0")
        encoders = {v.encoder for v in VIEWS.values()}
        for e, k in self.stack.items():
            if e not in encoders or not isinstance(k, int) or not 1 <= k <= self.window:
                self.invalid("stack", f"{e!r}: an encoder of {sorted(encoders)}, 1..window")
        # Entries of heads the model lacks are allowed (a named config narrowed by ``heads``).
        for h, k in self.head_window.items():
            if h not in spec.HEADS or not isinstance(k, int) or not 1 <= k <= self.window:
                self.invalid("head_window", f"{h!r}: a head, 1..window")
        for h, k in self.readout_steps.items():
            if h not in spec.HEADS or not isinstance(k, int) or not 1 <= k <= self.window_of(h):
                self.invalid("readout_steps", f"{h!r}: a head, 1..its window")

    # Fields added after checkpoints were shipped, and the value those checkpoints were built with.
    ADDED: ClassVar[dict[str, Any]] = {"head_window": {}, "stack": {}, "head_mlp": 0}

    def stack_of(self, encoder: str) -> int:
        """How many frames ``encoder`` reads stacked at each timestep."""
        return self.stack.get(encoder, 1)

    def window_of(self, head: str) -> int:
        """How many (final) timesteps of the window ``head``'s batches see."""
        return self.head_window.get(head, self.window)

    def readouts_of(self, head: str) -> int:
        """How many (final) timesteps carry ``head``'s readouts."""
        return self.readout_steps.get(head, self.window_of(head))

    @property
    def data_window(self) -> int:
        """The timesteps the heads read, their stacked frames included: a single-arm ``cpu``
        model reads 2 of the window's 5, so the loader builds and augments 2 frames a sample."""

        def frames(head: str) -> int:
            views = spec.head_inputs((head,))[0]
            stack = max((self.stack_of(VIEWS[v].encoder) for v in views), default=1)
            return self.window_of(head) + stack - 1

        return min(self.window, max(frames(h) for h in self.heads))

    @property
    def tokens_per_image(self) -> int:
        return self.encoder.cells(self.image_size)


def _paper() -> CrossFormerConfig:
    """The paper's size: 12 layers, 8 heads, width 512, MLP 2048, ResNet-26 encoders, 224 px."""
    return CrossFormerConfig(
        name="paper",
        image_size=224,
        window=5,
        token_dim=512,
        layers=12,
        attention_heads=8,
        mlp_dim=2048,
        dropout=0.1,
        encoder=EncoderConfig(
            widths=(64, 128, 256, 512),
            blocks=(2, 2, 2, 2),
            bottleneck=True,
            stem_width=64,
            stem_kernel=7,
            stem_pool=True,
            groups=32,
        ),
    )


def _cpu() -> CrossFormerConfig:
    """Sized for this project's 2-core CPU (docs/LEARNERS.md): 64 px, 16 projected tokens an
    image; the paper's 5-frame window for navigation and the quadruped; the arms and ALOHA one
    timestep whose workspace view holds its last 2 frames stacked (one encoder pass a sample,
    as the conv BC; ALOHA's wrists the last frame, as ACT), its readouts at that step
    (``bench/train_speed.py``)."""
    return CrossFormerConfig(
        name="cpu",
        readout_steps={"bimanual": 1},
        head_window={"single_arm": 1, "bimanual": 1},
        stack={"workspace": 2},
        encoder=EncoderConfig(tokens="projected"),
    )


def _cpu_paper_window() -> CrossFormerConfig:
    """The ``cpu`` config with the paper's 5-frame window on every head, a frame an encoder
    pass (the shipped checkpoints' config until the per-head windows): the ablation's
    baseline."""
    return replace(_cpu(), name="cpu_paper_window", head_window={}, stack={})


def _tiny() -> CrossFormerConfig:
    """For tests: a model that builds and steps in milliseconds."""
    return CrossFormerConfig(
        name="tiny",
        image_size=16,
        window=2,
        token_dim=32,
        layers=2,
        attention_heads=2,
        mlp_dim=64,
        encoder=TINY_ENCODER,
    )


def _small() -> CrossFormerConfig:
    """The single-robot baseline's size: the ``cpu`` config at half the depth and MLP width, as
    the paper shrinks its architecture for the smaller target datasets (5M to 95M against 130M)
    so it does not overfit them."""
    return replace(_cpu(), name="small", layers=2, mlp_dim=256)


CONFIGS = MappingProxyType(
    {
        "paper": _paper,
        "cpu": _cpu,
        "cpu_paper_window": _cpu_paper_window,
        "small": _small,
        "tiny": _tiny,
    }
)


def get_config(name: str, **overrides: Any) -> CrossFormerConfig:
    """A fresh config ``name`` with ``overrides``; an unknown name or field lists the valid ones."""
    return CrossFormerConfig.named(CONFIGS, name, **overrides)

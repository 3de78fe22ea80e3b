"""Checks every learned policy's typed config shares: how each head's chunks are executed, and
rebuilding a config from its JSON (``config.json`` of a checkpoint) with no field unknown or
missing, and building a named config with overrides. Errors name the config class and the field."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, field, fields, is_dataclass, replace
from typing import Any, ClassVar, NoReturn

from crossformer_bench import spec


def check_sizes(config: Any, names: tuple[str, ...]) -> None:
    """The fields ``names`` of ``config`` are positive integers, and its ``dropout`` (if it has
    one) lies in [0, 1); the error names the config class and the field."""
    owner = type(config).__name__
    for name in names:
        v = getattr(config, name)
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise ValueError(f"{owner}.{name} = {v!r}: must be a positive integer")
    dropout = getattr(config, "dropout", 0.0)
    if not 0.0 <= dropout < 1.0:
        raise ValueError(f"{owner}.dropout = {dropout!r}: must be in [0, 1)")


def check_execution(owner: str, heads: tuple[str, ...], execution: dict[str, Any]) -> None:
    """Each head of ``heads`` has ``{"mode": "receding"|"ensemble", "execute": None|1..chunk}``
    (the ``ChunkExecutor`` arguments)."""

    def bad(value, why):
        raise ValueError(f"{owner}.execution = {value!r}: {why}")

    for h in heads:
        e = execution.get(h)
        if e is None or set(e) != {"mode", "execute"}:
            bad(execution, f"head {h!r} needs {{'mode', 'execute'}}")
        if e["mode"] not in ("receding", "ensemble"):
            bad(e, "mode must be 'receding' or 'ensemble'")
        ex = e["execute"]
        if ex is not None and not (isinstance(ex, int) and 1 <= ex <= spec.HEADS[h].chunk):
            bad(e, f"execute must be None or 1..{spec.HEADS[h].chunk} for {h}")


def execution_field(defaults: Mapping[str, Mapping[str, Any]]) -> Any:
    """A config field defaulting to a fresh copy of ``defaults``, each head's executor arguments."""
    return field(default_factory=lambda: {h: dict(e) for h, e in defaults.items()})


def parse_execution(text: str) -> dict[str, dict[str, Any]]:
    """``"nav=2,single_arm=all,bimanual=ensemble"`` -> ``{head: {"mode", "execute"}}``: an
    evaluation's override of how a learned policy's chunks run (``evaluate --execute``); N
    executes the first N actions of each chunk, ``all`` the whole chunk, ``ensemble`` queries
    every step and averages (ACT). An unknown head, a bad value or N past the chunk is an
    error naming it."""
    out: dict[str, dict[str, Any]] = {}
    for item in filter(None, (t.strip() for t in text.split(","))):
        head, sep, value = item.partition("=")
        if not sep or head not in spec.HEADS:
            raise ValueError(
                f"--execute {item!r}: want HEAD=N|all|ensemble, HEAD one of {', '.join(spec.HEADS)}"
            )
        if value == "ensemble":
            out[head] = {"mode": "ensemble", "execute": None}
        elif value == "all":
            out[head] = {"mode": "receding", "execute": None}
        elif value.isdigit() and 1 <= int(value) <= spec.HEADS[head].chunk:
            out[head] = {"mode": "receding", "execute": int(value)}
        else:
            raise ValueError(
                f"--execute {item!r}: the value must be 1..{spec.HEADS[head].chunk} (the "
                f"{head} chunk), all or ensemble"
            )
    return out


def execution_text(execution: Mapping[str, Mapping[str, Any]]) -> str:
    """The canonical ``parse_execution`` text of ``execution`` (heads sorted)."""

    def value(e):
        if e["mode"] == "ensemble":
            return "ensemble"
        return "all" if e["execute"] is None else str(e["execute"])

    return ",".join(f"{h}={value(execution[h])}" for h in sorted(execution))


def check_fields(cls: type, what: str, d: Any) -> None:
    """``d`` is a JSON object holding exactly the fields of the dataclass ``cls``."""
    if not isinstance(d, dict):
        raise ValueError(f"a {what} config must be a JSON object, got {type(d).__name__}")
    names = {f.name for f in fields(cls)}
    unknown, missing = sorted(set(d) - names), sorted(names - set(d))
    if unknown or missing:
        raise ValueError(f"{what} config: unknown fields {unknown}, missing {missing}")


def named_config(configs: Mapping[str, Callable[[], Any]], what: str, name: str, **overrides):
    """A fresh config ``name`` of ``configs`` with ``overrides``; ``outer.inner`` overrides a field
    of a nested config (``encoder.tokens``). An unknown name or field lists the valid ones."""
    try:
        base = configs[name]()
    except KeyError:
        raise ValueError(f"unknown {what} config {name!r}; valid: {', '.join(configs)}") from None
    valid = {f.name for f in fields(base)}
    nested: dict[str, dict[str, Any]] = {}
    for key in [k for k in overrides if "." in k]:
        outer, inner = key.split(".", 1)
        nested.setdefault(outer, {})[inner] = overrides.pop(key)
    unknown = sorted((set(overrides) | set(nested)) - valid)
    if unknown:
        raise ValueError(f"unknown {what} config fields {unknown}; valid: {sorted(valid)}")
    for outer, inner in nested.items():
        sub = getattr(base, outer)
        names = {f.name for f in fields(sub)} if is_dataclass(sub) else set()
        bad = sorted(set(inner) - names)
        if bad:
            raise ValueError(
                f"unknown {what} config fields {[f'{outer}.{k}' for k in bad]}; valid: "
                f"{sorted(f'{outer}.{n}' for n in names)}"
            )
        overrides[outer] = replace(sub, **inner)
    return replace(base, **overrides)


class PolicyConfig:
    """The base of each learned policy's typed config (a frozen dataclass): the checks every
    policy's config shares, its JSON round trip (a checkpoint's ``config.json``) and its named
    sizes, declared once here.

    A subclass sets ``WHAT`` (its name in errors), ``TUPLES`` (tuple fields, lists in JSON),
    ``NESTED`` (sub-config fields and their class, rebuilt by ``from_dict(d, owner)``),
    ``ADDED`` (fields added after checkpoints were shipped, with the value those were built
    with), and for the shared checks ``SIZES`` (positive integer fields), ``ALLOWED_HEADS``
    (``heads`` is a non-empty subset of them) and ``ATTENTION`` (a width field that
    ``attention_heads`` must divide). The checks run in ``__post_init__`` (a field's image
    encoder, if it has one, must divide ``image_size``; every head has its execution); a
    subclass's own ``__post_init__`` calls this one first, then ``invalid`` for its own fields.
    """

    WHAT: ClassVar[str] = ""
    TUPLES: ClassVar[tuple[str, ...]] = ("heads",)
    NESTED: ClassVar[dict[str, Any]] = {}
    ADDED: ClassVar[dict[str, Any]] = {}
    SIZES: ClassVar[tuple[str, ...]] = ("image_size", "window")
    ALLOWED_HEADS: ClassVar[tuple[str, ...]] = tuple(spec.HEADS)
    ATTENTION: ClassVar[str | None] = None

    def invalid(self, name: str, why: str) -> NoReturn:
        """Raise the error of a bad field: the config class, the field, its value and why."""
        raise ValueError(f"{type(self).__name__}.{name} = {getattr(self, name)!r}: {why}")

    def __post_init__(self):
        for name in self.TUPLES:  # ``--set heads=["nav"]`` and config.json give JSON lists
            object.__setattr__(self, name, tuple(getattr(self, name)))
        check_sizes(self, self.SIZES)
        allowed = self.ALLOWED_HEADS
        if not self.heads or any(h not in allowed for h in self.heads):
            if len(allowed) == 1:
                self.invalid("heads", f"the {self.WHAT} policy has the {allowed[0]} head only")
            self.invalid("heads", f"must be a non-empty subset of {allowed}")
        if self.ATTENTION and getattr(self, self.ATTENTION) % self.attention_heads:
            self.invalid(self.ATTENTION, f"not divisible by {self.attention_heads} heads")
        encoder = getattr(self, "encoder", None)
        if encoder is not None and self.image_size % encoder.stride:
            self.invalid("image_size", f"not a multiple of the encoder's stride {encoder.stride}")
        check_execution(type(self).__name__, self.heads, self.execution)

    def to_dict(self) -> dict[str, Any]:
        """The config as JSON-ready values: tuples as lists, sub-configs as their dicts."""
        d = asdict(self)
        for name in self.TUPLES:
            d[name] = list(getattr(self, name))
        for name in self.NESTED:
            d[name] = getattr(self, name).to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Any):
        """Rebuild a config from ``to_dict``; an unknown or missing field is an error, a field
        of ``ADDED`` missing takes the value older checkpoints were built with."""
        if isinstance(d, dict):
            d = {**{k: v for k, v in cls.ADDED.items() if k not in d}, **d}
        check_fields(cls, cls.WHAT, d)
        values = dict(d)
        for name, sub in cls.NESTED.items():
            values[name] = sub.from_dict(d[name], cls.WHAT)
        for name in cls.TUPLES:
            values[name] = tuple(d[name])
        return cls(**values)

    @property
    def data_window(self) -> int:
        """How many timesteps of a training window the model reads (the loader builds no more)."""
        return self.window

    @classmethod
    def named(cls, configs: Mapping[str, Callable[[], Any]], name: str, **overrides: Any):
        """A fresh config ``name`` of ``configs`` (the policy's named sizes) with
        ``overrides`` (``named_config``)."""
        return named_config(configs, cls.WHAT, name, **overrides)

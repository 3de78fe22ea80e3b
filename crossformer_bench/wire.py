"""The remote-policy wire format: msgpack with numpy arrays, as openpi's websocket policy servers
speak it, so a server or client from that ecosystem talks to ours unchanged.

An array travels as a map ``{b"__ndarray__": True, b"data": <bytes>, b"dtype": "<f4", b"shape":
[...]}`` and a numpy scalar as ``{b"__npgeneric__": True, b"data": <value>, b"dtype": ...}`` (the
keys are msgpack binary strings). Decoding builds arrays only of plain numeric dtypes (bool,
integers, floats) and checks the byte count against the shape: nothing is ever unpickled, and an
object or void dtype from the network is refused.

The exchange (``crossformer_bench.serve`` and ``policies/remote.py``): on connect the server sends
its metadata (a map); then each client message is one observation map and each reply a map with
``actions``; a server that cannot answer sends the reason as a text frame and closes.
"""

from __future__ import annotations

from typing import Any

import msgpack
import numpy as np

NUMERIC_KINDS = "biuf"  # bool, signed and unsigned integers, floats
CONTROL = "crossformer_bench"  # a request's map of what the server needs beyond the observation
MAX_MESSAGE = 64 * 2**20  # bytes; an observation of every camera at 256 px is far below
ARRAY_KEY, SCALAR_KEY = b"__ndarray__", b"__npgeneric__"


class WireError(ValueError):
    """A message that is not valid msgpack, or holds an array this format refuses."""


def _encode(obj: Any) -> Any:
    if isinstance(obj, np.ndarray | np.generic) and obj.dtype.kind not in NUMERIC_KINDS:
        raise WireError(f"cannot send an array of dtype {obj.dtype}: only bool, int, float")
    if isinstance(obj, np.ndarray):
        a = np.ascontiguousarray(obj)
        return {ARRAY_KEY: True, b"data": a.tobytes(), b"dtype": a.dtype.str, b"shape": a.shape}
    if isinstance(obj, np.generic):
        return {SCALAR_KEY: True, b"data": obj.item(), b"dtype": obj.dtype.str}
    raise TypeError(f"cannot send a {type(obj).__name__}")


def _dtype(code: Any) -> np.dtype:
    try:
        dtype = np.dtype(code.decode() if isinstance(code, bytes) else str(code))
    except TypeError as e:
        raise WireError(f"unknown dtype {code!r}") from e
    if dtype.kind not in NUMERIC_KINDS:
        raise WireError(f"refused an array of dtype {dtype}: only bool, int, float")
    return dtype


def _decode(obj: dict) -> Any:
    if ARRAY_KEY in obj:
        dtype = _dtype(obj.get(b"dtype"))
        shape = tuple(int(n) for n in obj.get(b"shape", ()))
        data = obj.get(b"data", b"")
        if any(n < 0 for n in shape) or len(data) != int(np.prod(shape)) * dtype.itemsize:
            raise WireError(f"array of shape {shape} and dtype {dtype} with {len(data)} bytes")
        return np.frombuffer(data, dtype=dtype).reshape(shape).copy()
    if SCALAR_KEY in obj:
        return _dtype(obj.get(b"dtype")).type(obj.get(b"data"))
    return obj


def packb(obj: Any) -> bytes:
    """Encode ``obj`` (maps, lists, numbers, strings, numpy arrays and scalars)."""
    return msgpack.packb(obj, default=_encode, use_bin_type=True)


def unpackb(data: bytes) -> Any:
    """Decode a message; ``WireError`` names what is wrong with a malformed one."""
    if not isinstance(data, bytes | bytearray):
        raise WireError(f"expected a binary message, got {type(data).__name__}")
    try:
        return msgpack.unpackb(data, object_hook=_decode, raw=False, strict_map_key=False)
    except WireError:
        raise
    except Exception as e:  # msgpack's ExtraData, FormatError, StackError, ValueError, ...
        raise WireError(f"not a msgpack message: {type(e).__name__}: {e}") from None

"""What every part of the package shares: the error classes, the call that
maps the library's errors onto them, and the checks of arrays and keywords."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import numpy as np

from . import _calbench

PathLike = Union[str, "os.PathLike[str]"]


class Error(Exception):
    """Base class of calbench's errors; the message is the command line's
    one-line message (naming the file, key, line or argument)."""


class InputError(Error, ValueError):
    """A description, data file, setting or array that is wrong."""


class MissingFileError(Error, FileNotFoundError):
    """A file that does not exist."""


class CalibrationError(Error):
    """The identification refused (e.g. a correction 10× implausible): no
    calibrated robot."""


_KINDS = {
    "input": InputError,
    "missing_file": MissingFileError,
    "calibration": CalibrationError,
}


def _call(f: Any, *args: Any) -> Any:
    """``f(*args)`` with the extension's errors raised as the package's."""
    try:
        return f(*args)
    except _calbench.CalbenchError as e:
        kind, message = e.args if len(e.args) == 2 else ("error", str(e))
        raise _KINDS.get(kind, Error)(message) from None


def _array(name: str, value: Any, ndim: int, shape: str) -> np.ndarray:
    """`value` as a float64 C-contiguous array of `ndim` dimensions (no copy
    when it already is one); lists, integer arrays and strided views are
    converted, float32, complex and non-numeric input are errors."""
    a = np.asarray(value)
    if a.dtype.kind not in "fiub" or (a.dtype.kind == "f" and a.dtype != np.float64):
        raise InputError(
            f"{name}: dtype {a.dtype}, expected float64 (shape {shape}); "
            "calbench computes in float64 and does not convert lower precision silently"
        )
    if a.ndim != ndim:
        raise InputError(f"{name}: shape {a.shape}, expected {shape}")
    if a.size == 0:
        raise InputError(f"{name}: empty, expected {shape}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _str(name: str, v: Any, optional: bool = False) -> Optional[str]:
    """A keyword that must be a string (None where ``optional``)."""
    if v is None and optional:
        return None
    if not isinstance(v, str):
        raise TypeError(f"{name}: expected a string, got {type(v).__name__} {v!r}")
    return v


def _num(name: str, v: Any, positive: bool = False, optional: bool = False) -> Optional[float]:
    """A keyword that must be a finite number (> 0 where ``positive``)."""
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {type(v).__name__} {v!r}")
    f = float(v)
    if not np.isfinite(f) or (positive and f <= 0):
        raise ValueError(f"{name}: expected a finite{' positive' if positive else ''} number, got {f}")
    return f


def _count(name: str, v: Any, least: int = 0, optional: bool = False) -> Optional[int]:
    """A keyword that must be a whole number ≥ ``least``."""
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name}: expected a whole number, got {type(v).__name__} {v!r}")
    if int(v) < least:
        raise ValueError(f"{name}: expected at least {least}, got {int(v)}")
    return int(v)

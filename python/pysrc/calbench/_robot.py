"""``Robot``: a robot description with its parameter values."""

from __future__ import annotations

import os
from typing import Any, Optional

import numpy as np

from . import _calbench
from ._common import InputError, PathLike, _array, _call, _count


#: Most measured points a robot may be given (``Robot.with_points``).
MAX_POINTS = 10_000


class Robot:
    """A robot: its calibration model and parameter values (the
    description's nominal values, or a calibration's)."""

    def __init__(self, inner: Any) -> None:
        self._inner = inner

    @staticmethod
    def from_urdf(path: PathLike, root: Optional[str] = None, tip: Optional[str] = None) -> "Robot":
        """The chain of a URDF from link ``root`` (default its root) to
        ``tip`` (default the only leaf), one measured point at the tip."""
        return Robot(_call(_calbench.Robot.load, os.fspath(path), root, tip))

    @staticmethod
    def from_toml(path: PathLike) -> "Robot":
        """A polygon-model TOML (docs/reference/file-formats.md)."""
        return Robot(_call(_calbench.Robot.load, os.fspath(path), None, None))

    @staticmethod
    def from_calibrated(path: PathLike) -> "Robot":
        """A calibrated robot: a ``bench calibrate`` output directory (its
        ``calibrated.toml``, checked against the ``report.json`` beside it)
        or a ``calibrated.toml``."""
        return Robot(_call(_calbench.Robot.load_calibrated, os.fspath(path)))

    @property
    def joint_names(self) -> list[str]:
        """Joint names, base to tip."""
        return list(self._inner.joint_names)

    @property
    def point_names(self) -> list[str]:
        """Measured-point names."""
        return list(self._inner.point_names)

    @property
    def dof(self) -> int:
        """Number of joints."""
        return int(self._inner.dof)

    def with_points(self, count: int) -> "Robot":
        """The robot with ``count`` measured points (a description of one
        point stands for all of them)."""
        n = _count("count", count, least=1)
        if n > MAX_POINTS:
            raise ValueError(f"count: at most {MAX_POINTS} measured points, got {n}")
        return Robot(_call(self._inner.with_points, n))

    def forward(self, q: Any, directions: Optional[Any] = None) -> np.ndarray:
        """Positions (m) of every measured point at each pose: ``q`` of shape
        (n, dof) in rad / m gives (n, points, 3), in the measuring frame (the
        description's base, or a calibration's registered frame); the
        non-geometric parameters act as in the identification, the
        approach-direction terms on ``directions`` ((n, dof) signs of each
        joint's last move before the pose: −1, 0, +1), by default the moves
        in the rows' order, as ``calibrate`` reads them."""
        qa = _array("q", q, 2, f"(n, {self.dof})")
        if qa.shape[1] != self.dof:
            raise InputError(f"q: shape {qa.shape}, expected (n, {self.dof})")
        da = None
        if directions is not None:
            da = _array("directions", directions, 2, f"{qa.shape}")
            if da.shape != qa.shape:
                raise InputError(f"directions: shape {da.shape}, expected {qa.shape}")
        return _call(self._inner.forward, qa, da)

    def write_toml(self, path: PathLike) -> None:
        """Writes the polygon-model TOML (``bench describe``)."""
        with open(path, "w", encoding="utf-8") as f:
            f.write(self._inner.toml_string())

    def write_urdf(self, path: PathLike, root: Optional[str] = None) -> None:
        """Writes a URDF of the geometry at the robot's parameter values,
        rooted at the robot's root link (``root="robot"``: the registered
        base is not in it) or at a ``measuring_frame`` link above it
        (``root="measuring"``: its forward kinematics are ``forward``'s);
        by default as the calibration's ``urdf_root`` said (``robot``)."""
        text = _call(self._inner.urdf_string, root)
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)

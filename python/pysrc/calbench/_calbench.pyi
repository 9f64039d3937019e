"""Type stubs of the extension module (the package's __init__ wraps it)."""
from typing import Any, Callable, Optional, Tuple

Progress = Optional[Callable[[str, str, int, int], Any]]

import numpy as np
import numpy.typing as npt

__version__: str

class CalbenchError(Exception): ...

class Robot:
    @staticmethod
    def load(path: str, root: Optional[str] = None, tip: Optional[str] = None) -> Robot: ...
    @staticmethod
    def load_calibrated(path: str) -> Robot: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def point_names(self) -> list[str]: ...
    @property
    def dof(self) -> int: ...
    def with_points(self, count: int) -> Robot: ...
    def forward(
        self, q: npt.NDArray[np.float64], directions: Optional[npt.NDArray[np.float64]] = None
    ) -> npt.NDArray[np.float64]: ...
    def toml_string(self) -> str: ...
    def urdf_string(self) -> str: ...

class Calibration:
    def report_json(self) -> str: ...
    def outputs(self) -> dict[str, str]: ...
    def robot(self) -> Robot: ...
    def write(self, dir: str) -> None: ...

def calibrate_defaults() -> str: ...
def calibrate(
    robot: Robot,
    q: npt.NDArray[np.float64],
    points: npt.NDArray[np.float64],
    split: Optional[npt.NDArray[np.bool_]],
    verify_q: Optional[npt.NDArray[np.float64]],
    verify_points: Optional[npt.NDArray[np.float64]],
    settings: str,
    source: str,
    verify_source: str,
) -> Calibration: ...

class SessionsCalibration:
    def report_json(self) -> str: ...
    def outputs(self) -> dict[str, str]: ...
    def write(self, dir: str) -> None: ...

def calibrate_sessions(
    robot: Robot,
    sessions: list[
        Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], Optional[npt.NDArray[np.bool_]]]
    ],
    names: list[str],
    settings: str,
) -> SessionsCalibration: ...

class Verification:
    def report_json(self) -> str: ...
    def outputs(self) -> dict[str, str]: ...
    def write(self, dir: str) -> None: ...

def verify_defaults() -> str: ...
def verify(
    calibrated: Robot,
    q: npt.NDArray[np.float64],
    points: npt.NDArray[np.float64],
    nominal: Optional[Robot],
    source: str,
    allow_outside_limits: bool,
    length_unit: str,
    angle_unit: str,
) -> Verification: ...
def load_measurements(
    robot: Robot, path: str, length_unit: str, angle_unit: str
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_]]: ...
def simulate(
    scenario: str, poses: int, verif: int, robot: int, session: int, seed: Optional[int]
) -> Tuple[
    Robot,
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.bool_],
    list[str],
    int,
]: ...
class Run:
    @property
    def scenario(self) -> str: ...
    @property
    def out(self) -> Optional[str]: ...
    def summary_json(self) -> str: ...
    def outputs(self) -> dict[str, str]: ...
    def write(self, dir: str) -> None: ...

class Study:
    def outputs(self) -> dict[str, str]: ...
    def write(self, dir: str) -> None: ...

def run(
    scenarios: list[str],
    robots: Optional[int],
    plans: Optional[int],
    threads: Optional[int],
    out: Optional[str],
    select: Optional[str],
    shard: Optional[str],
    resume: bool,
    use_plan_cache: bool,
    progress: Progress,
) -> list[Run]: ...
def merge(dirs: list[str], out: Optional[str]) -> Run: ...
def study(
    scenario: str,
    robots: int,
    target_mm: Optional[float],
    threads: Optional[int],
    use_plan_cache: bool,
    absorption: Optional[bool],
    progress: Progress,
) -> Study: ...
def study_stages() -> list[str]: ...
def init_scenario(
    robot: str,
    out: str,
    root: Optional[str],
    tip: Optional[str],
    instrument: str,
    noise: Optional[float],
    tool: Optional[list[float]],
    payload_kg: Optional[float],
    truth_from: Optional[str],
) -> tuple[list[str], list[str], list[str]]: ...
def simulate_default_poses() -> int: ...
def study_default_robots() -> int: ...
def check(
    run: str, baseline: str, tol_mm: float, tol_rel: float, alpha: float, allow_other_scenario: bool
) -> tuple[str, str]: ...
def check_defaults() -> tuple[float, float, float]: ...


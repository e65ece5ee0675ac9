# Type stubs of the extension endo._endo (written by hand; tests/test_stubs.py checks that
# every public name and member of the extension is declared here, and nothing more).
import os
from typing import Any, ClassVar, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

__version__: str

PathLike = Union[str, os.PathLike]
F64 = NDArray[np.float64]

# --- errors ---------------------------------------------------------------------------------
class Error(Exception):
    exit_code: ClassVar[int]

class RobotFileError(Error): ...
class DatasetError(Error): ...

class SolveError(Error):
    result: Any

class DeviceError(Error): ...
class SerialError(Error): ...
class SerialOpenError(SerialError): ...
class DisconnectedError(SerialError): ...
class DeviceTimeoutError(SerialError): ...

# --- robot files, mappings, kinematics ------------------------------------------------------
def default_robot_path() -> str: ...
def load_robot(path: Optional[PathLike] = None) -> Robot: ...
def arc_frame(theta1_rad: float, theta2_rad: float, length_mm: float, s_mm: float) -> F64: ...

class ServoCommands:
    pull_mm: F64
    servo_deg: F64
    pulse_us: F64
    ticks: NDArray[np.uint16]
    limit: NDArray[np.uint8]
    achieved_pull_mm: F64
    clamped: NDArray[np.int32]

class Frames:
    discs: F64
    segment_of_disc: NDArray[np.int32]
    segment_ends: F64
    tip: F64
    @property
    def positions_mm(self) -> F64: ...

class CosseratWarmStart:
    def __init__(self) -> None: ...
    @property
    def valid(self) -> bool: ...
    def reset(self) -> None: ...

class CosseratResult:
    @property
    def ok(self) -> bool: ...
    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def iterations(self) -> int: ...
    @property
    def integrations(self) -> int: ...
    @property
    def jacobians(self) -> int: ...
    @property
    def residual(self) -> float: ...
    @property
    def tensions_N(self) -> F64: ...
    @property
    def length_change_mm(self) -> F64: ...
    @property
    def slack_mm(self) -> F64: ...
    @property
    def base_force_N(self) -> F64: ...
    @property
    def base_moment_Nmm(self) -> F64: ...
    @property
    def min_disc_clearance_mm(self) -> float: ...
    @property
    def discs(self) -> F64: ...
    @property
    def segment_of_disc(self) -> NDArray[np.int32]: ...
    @property
    def segment_ends(self) -> F64: ...
    @property
    def tip(self) -> F64: ...
    @property
    def s_mm(self) -> F64: ...
    @property
    def positions_mm(self) -> F64: ...
    @property
    def rotations(self) -> F64: ...
    @property
    def forces_N(self) -> F64: ...
    @property
    def moments_Nmm(self) -> F64: ...
    @property
    def curvatures_per_mm(self) -> F64: ...
    @property
    def sample_segments(self) -> NDArray[np.int32]: ...

class Workspace:
    model: str
    mapping: str
    @property
    def stats(self) -> Dict[str, Any]: ...
    @property
    def index(self) -> NDArray[np.int64]: ...
    @property
    def theta1_deg(self) -> F64: ...
    @property
    def theta2_deg(self) -> F64: ...
    @property
    def tip_mm(self) -> F64: ...
    @property
    def tip_axis(self) -> F64: ...
    @property
    def cc_tip_mm(self) -> F64: ...
    @property
    def min_z_mm(self) -> F64: ...
    @property
    def clamped(self) -> NDArray[np.int32]: ...
    @property
    def servo_deg(self) -> F64: ...
    @property
    def iterations(self) -> NDArray[np.int32]: ...
    def write_csv(self, path: PathLike) -> None: ...
    def __len__(self) -> int: ...

class IkResult:
    @property
    def ok(self) -> bool: ...
    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def theta1_deg(self) -> Optional[F64]: ...
    @property
    def theta2_deg(self) -> Optional[F64]: ...
    @property
    def x(self) -> F64: ...
    @property
    def tip_mm(self) -> F64: ...
    @property
    def tip_axis(self) -> F64: ...
    @property
    def position_error_mm(self) -> float: ...
    @property
    def direction_error_rad(self) -> float: ...
    @property
    def goal_value(self) -> float: ...
    @property
    def pull_mm(self) -> F64: ...
    @property
    def servo_deg(self) -> F64: ...
    @property
    def ticks(self) -> NDArray[np.uint16]: ...
    @property
    def limit(self) -> NDArray[np.uint8]: ...
    @property
    def constraints(self) -> Dict[str, Any]: ...
    @property
    def jacobian(self) -> F64: ...
    @property
    def nearest_mm(self) -> F64: ...
    @property
    def nearest_distance_mm(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def starts(self) -> int: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def warm(self) -> bool: ...

class IkSolver:
    def solve(
        self,
        to_mm: ArrayLike,
        direction: Optional[ArrayLike] = None,
        *,
        from_theta1_deg: Optional[ArrayLike] = None,
        from_theta2_deg: Optional[ArrayLike] = None,
        check: bool = True,
    ) -> IkResult: ...
    def reset(self) -> None: ...
    def set_warm_start(self, theta1_deg: ArrayLike, theta2_deg: ArrayLike) -> None: ...

# --- calibration ----------------------------------------------------------------------------
class Dataset:
    @staticmethod
    def read(
        path: PathLike, robot: Robot, mapping: Optional[PathLike] = None, require_tip: bool = True
    ) -> Dataset: ...
    @staticmethod
    def parse(text: str, path: str, robot: Robot, require_tip: bool = True) -> Dataset: ...
    source: str
    has_time: bool
    has_split: bool
    has_tip: bool
    @property
    def kind(self) -> str: ...
    @property
    def command(self) -> F64: ...
    @property
    def tip_mm(self) -> F64: ...
    @property
    def time_s(self) -> F64: ...
    @property
    def split(self) -> List[str]: ...
    @property
    def labels(self) -> List[str]: ...
    @property
    def lines(self) -> List[int]: ...
    def write(self, path: PathLike) -> None: ...
    def __len__(self) -> int: ...

class FitReport:
    converged: bool
    message: str
    undetermined: List[str]
    notes: List[str]
    rows_fitted: int
    rows_left_out: int
    iterations: int
    starts_run: int
    seconds: float
    cost_initial: float
    cost_final: float
    calibrated: Robot
    @property
    def model(self) -> str: ...
    @property
    def estimates(self) -> List[Dict[str, Any]]: ...
    @property
    def correlations(self) -> List[Tuple[str, str, float]]: ...
    def robot_file_text(
        self, text: str, dataset: str, date: str, train_rmse_mm: float, heldout_rmse_mm: float = -1.0
    ) -> str: ...

# --- the robot --------------------------------------------------------------------------------
class Robot:
    @staticmethod
    def load(path: Optional[PathLike] = None) -> Robot: ...
    @staticmethod
    def from_text(text: str, path: str = "<text>") -> Robot: ...
    name: str
    source_path: str
    default_mapping: str
    currency: str
    @property
    def segment_count(self) -> int: ...
    @property
    def spine_length_mm(self) -> float: ...
    @property
    def tendon_counts(self) -> List[int]: ...
    @property
    def tendon_count(self) -> int: ...
    @property
    def segment_lengths_mm(self) -> F64: ...
    @property
    def max_bend_deg(self) -> F64: ...
    @property
    def disc_counts(self) -> List[int]: ...
    @property
    def tendon_angle_deg(self) -> F64: ...
    @property
    def tendon_offset_mm(self) -> F64: ...
    @property
    def pulley_radius_mm(self) -> F64: ...
    @property
    def channels(self) -> F64: ...
    @property
    def servo_zero_deg(self) -> F64: ...
    @property
    def gravity_direction(self) -> F64: ...
    @property
    def gripper_channel(self) -> Optional[int]: ...
    @property
    def bom(self) -> List[Tuple[str, str, float]]: ...
    def design(self) -> Dict[str, Any]: ...
    def tendon_pulls(
        self,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        *,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
        mapping: Optional[str] = None,
        clamp: bool = False,
    ) -> F64: ...
    def servo_commands(
        self,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        *,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
        mapping: Optional[str] = None,
        clamp: bool = False,
    ) -> ServoCommands: ...
    def servo_commands_from_pulls(self, pull_mm: ArrayLike) -> ServoCommands: ...
    def fk(
        self,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        *,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
        model: str = "cc",
    ) -> Frames: ...
    def tip_positions(
        self,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        *,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
    ) -> F64: ...
    def tip_frames(
        self,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        *,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
        model: str = "cc",
    ) -> F64: ...
    def backbone(
        self,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        *,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
        samples_per_segment: int = 16,
    ) -> F64: ...
    def lowest_backbone_z_mm(
        self,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        *,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
        samples_per_segment: int = 16,
    ) -> F64: ...
    def solve_cosserat(
        self,
        *,
        tensions_N: Optional[ArrayLike] = None,
        displacements_mm: Optional[ArrayLike] = None,
        theta1_deg: Optional[ArrayLike] = None,
        theta2_deg: Optional[ArrayLike] = None,
        theta1_rad: Optional[ArrayLike] = None,
        theta2_rad: Optional[ArrayLike] = None,
        mapping: Optional[str] = None,
        clamp: bool = False,
        gravity_mps2: Optional[ArrayLike] = None,
        base_rotation: Optional[ArrayLike] = None,
        tip_force_N: Optional[ArrayLike] = None,
        tip_moment_Nmm: Optional[ArrayLike] = None,
        steps_per_gap: int = 2,
        max_iterations: int = 60,
        moment_tolerance_Nmm: float = 1e-08,
        length_tolerance_mm: float = 1e-08,
        record_samples: bool = True,
        warm: Optional[CosseratWarmStart] = None,
        check: bool = True,
    ) -> CosseratResult: ...
    def solve_cosserat_sequence(
        self,
        displacements_mm: ArrayLike,
        *,
        gravity_mps2: Optional[ArrayLike] = None,
        base_rotation: Optional[ArrayLike] = None,
        tip_force_N: Optional[ArrayLike] = None,
        tip_moment_Nmm: Optional[ArrayLike] = None,
        steps_per_gap: int = 2,
        max_iterations: int = 60,
        moment_tolerance_Nmm: float = 1e-08,
        length_tolerance_mm: float = 1e-08,
        record_samples: bool = False,
        warm: Optional[CosseratWarmStart] = None,
    ) -> List[CosseratResult]: ...
    def cc_pose_from_displacements(self, displacements_mm: ArrayLike) -> Dict[str, Any]: ...
    def explore_workspace(
        self,
        *,
        model: str = "cc",
        mapping: Optional[str] = None,
        directions: int = 4,
        bends: int = 3,
        gravity_mps2: Optional[ArrayLike] = None,
    ) -> Workspace: ...
    def exploration_poses(self, *, directions: int = 4, bends: int = 3) -> Tuple[F64, F64]: ...
    def ik_solver(
        self,
        *,
        model: str = "cc",
        mapping: Optional[str] = None,
        goal: str = "closest",
        command: str = "pose",
        tolerance_mm: float = 0.05,
        gravity_mps2: Optional[ArrayLike] = None,
        tip_force_N: Optional[ArrayLike] = None,
        max_starts: int = 16,
        seed: int = 12345,
    ) -> IkSolver: ...
    def ik(
        self,
        to_mm: ArrayLike,
        direction: Optional[ArrayLike] = None,
        *,
        model: str = "cc",
        mapping: Optional[str] = None,
        goal: str = "closest",
        command: str = "pose",
        tolerance_mm: float = 0.05,
        gravity_mps2: Optional[ArrayLike] = None,
        tip_force_N: Optional[ArrayLike] = None,
        from_theta1_deg: Optional[ArrayLike] = None,
        from_theta2_deg: Optional[ArrayLike] = None,
        check: bool = True,
    ) -> IkResult: ...
    def command_displacements(self, dataset: Dataset) -> F64: ...
    def predict_tips(
        self, dataset: Dataset, *, model: str = "cc", gravity: bool = True
    ) -> Dict[str, Any]: ...
    def evaluate(
        self, dataset: Dataset, *, models: Union[str, Sequence[str]] = "cc", gravity: bool = True
    ) -> Dict[str, Any]: ...
    def calibrate(
        self,
        dataset: Dataset,
        *,
        groups: Union[str, Sequence[str]] = "zeros,base,marker",
        model: str = "cc",
        loss: str = "huber",
        starts: int = 3,
        max_iterations: int = 100,
        max_rows: int = 0,
        gravity: bool = True,
        seed: int = 1,
    ) -> FitReport: ...

# --- the serial client ------------------------------------------------------------------------
class MoveReply:
    move_ms: int
    clamped: int

class ServoReading:
    channel: int
    angle_deg: float
    target_deg: float
    pulse_us: float
    ticks: int

class DeviceStatus:
    state: str
    move_ms: float
    watchdog_tripped: bool
    fields: Dict[str, str]

class Reply:
    ok: bool
    final_line: str
    lines: List[str]
    notices: List[str]
    data: str
    @property
    def error_reason(self) -> str: ...

class Device:
    def __init__(
        self,
        port: str,
        *,
        baud: int = 115200,
        timeout_ms: int = 2000,
        strict: bool = False,
        boot_wait_ms: int = 2500,
        boot_quiet_ms: int = 300,
    ) -> None: ...
    @property
    def port(self) -> str: ...
    @property
    def boot_lines(self) -> List[str]: ...
    @property
    def closed(self) -> bool: ...
    @property
    def capabilities(self) -> Dict[str, Any]: ...
    def pose(self, theta1_deg: Sequence[float], theta2_deg: Sequence[float]) -> MoveReply: ...
    def commanded_pose(self) -> Tuple[List[float], List[float]]: ...
    def segment(self, index: int, theta1_deg: float, theta2_deg: float) -> MoveReply: ...
    def servo(
        self, channel: int, angle_deg: Optional[float] = None
    ) -> Union[ServoReading, MoveReply]: ...
    def gripper(
        self, command: Union[None, str, float] = None
    ) -> Union[MoveReply, Dict[str, float]]: ...
    def status(self) -> DeviceStatus: ...
    def wait(self) -> int: ...
    def stop(self) -> None: ...
    def relax(self) -> None: ...
    def call(self, line: str) -> str: ...
    def request(self, line: str) -> Reply: ...
    def close(self) -> None: ...
    def __enter__(self) -> Device: ...
    def __exit__(self, *args: object) -> None: ...

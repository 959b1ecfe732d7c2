"""stereocell: a stereo rig over a work table -> rectified images,
disparity, a metric point cloud (mm, left rectified camera frame), the
objects on the table and a cube model.

Images are numpy arrays as cv2.imread gives them (HxW or HxWx3 uint8,
BGR); disparity is float32 HxW, NaN where unmeasured; clouds are (N, 3)
float32 mm with (N, 3) uint8 RGB colours. Keyword arguments are named as
the CLI's flags, with the same defaults.
"""
from typing import Any, Dict, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

class Error(Exception):
    """A failure of the work itself (an unreadable file, no table, a rig
    that is not usable), with the CLI's message. Bad arguments raise
    ValueError."""

class Rig:
    """A calibrated stereo rig. Millimetres and pixels."""

    @staticmethod
    def load(path: str) -> "Rig":
        """Reads rig.yaml (from calibrate) or a Middlebury calib.txt."""
    def save(self, path: str) -> None:
        """Writes the rig as rig.yaml (with its rectification), atomically."""
    @property
    def image_size(self) -> Tuple[int, int]:
        """(width, height) in pixels."""
    @property
    def K1(self) -> npt.NDArray[np.float64]: ...
    @property
    def K2(self) -> npt.NDArray[np.float64]: ...
    @property
    def D1(self) -> npt.NDArray[np.float64]: ...
    @property
    def D2(self) -> npt.NDArray[np.float64]: ...
    @property
    def R(self) -> npt.NDArray[np.float64]:
        """Rotation from the left camera's frame to the right's."""
    @property
    def T(self) -> npt.NDArray[np.float64]:
        """Translation from the left camera's frame to the right's, mm."""
    @property
    def baseline_mm(self) -> float: ...
    @property
    def P1(self) -> npt.NDArray[np.float64]:
        """Left rectified projection, 3x4."""
    @property
    def P2(self) -> npt.NDArray[np.float64]:
        """Right rectified projection, 3x4."""
    @property
    def Q(self) -> npt.NDArray[np.float64]:
        """Disparity-to-depth matrix, 4x4, mm."""

def calibrate(
    left_paths: Sequence[str],
    right_paths: Sequence[str],
    board: Tuple[int, int] = (9, 6),
    square_mm: float = 25.0,
    detector: str = "auto",
    max_rms_px: float = 1.0,
    alpha: float = 0.0,
    uncertainty: bool = True,
    swap: bool = False,
    board_type: str = "chessboard",
    marker_mm: float = 0.0,
    dictionary: str = "DICT_5X5_100",
) -> Tuple[Rig, Dict[str, Any]]:
    """Stereo calibration from board pairs (board in INNER corners,
    COLSxROWS; board_type 'charuco' counts squares and needs marker_mm and
    dictionary; 'circles' and 'acircles' count circles as OpenCV does) ->
    (rig, the dict `calibrate --json` writes)."""

def rectify(
    left: npt.NDArray[np.uint8], right: npt.NDArray[np.uint8], rig: Rig
) -> Tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
    """The pair rectified with the rig."""

def disparity(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    rig: Optional[Rig] = None,
    matcher: str = "sgm",
    num_disparities: int = 128,
    min_disparity: int = 0,
    wls: bool = False,
) -> npt.NDArray[np.float32]:
    """Dense disparity of a rectified pair (rectified first when a rig is
    given): float32 HxW px, NaN where there is no estimate."""

def cloud(
    disparity: npt.NDArray[np.float32],
    left: npt.NDArray[np.uint8],
    rig: Rig,
    max_depth_mm: float = 1e7,
) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.uint8]]:
    """(points (N, 3) mm, left rectified frame; colours (N, 3) RGB)."""

def clean(
    points: npt.NDArray[np.float32],
    colours: Optional[npt.NDArray[np.uint8]] = None,
    *,
    voxel_mm: float = 0.0,
    outlier_neighbours: int = 0,
    outlier_std: float = 2.0,
    radius_points: int = 0,
    radius_mm: float = 5.0,
    table_band_mm: float = ...,
    table_tilt_deg: float = ...,
    remove_walls: int = 0,
    remove_table: bool = False,
    table: Optional[str] = None,
    no_table: bool = False,
    frame: str = "table",
    crop: Optional[Tuple[float, float, float, float, float, float]] = None,
) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.uint8], Dict[str, Any]]:
    """As `stereocell clean`: (points, colours, report)."""

def objects(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    rig: Rig,
    *,
    rectified: bool = False,
    stage_distance_mm: float = 0.0,
    max_height_mm: float = 450.0,
    table: Optional[str] = None,
    table_plane: Optional[str] = None,
    no_dense: bool = False,
    matcher: str = "sgm",
    num_disparities: Optional[int] = None,
    min_disparity: int = 0,
) -> Dict[str, Any]:
    """The objects on the table: the dict of objects.json."""

def run(
    left: npt.NDArray[np.uint8],
    right: npt.NDArray[np.uint8],
    rig: Rig,
    out_dir: Optional[str] = None,
    *,
    rectified: bool = False,
    stage_distance_mm: float = 0.0,
    max_height_mm: float = 450.0,
    table: Optional[str] = None,
    table_plane: Optional[str] = None,
    matcher: str = "sgm",
    num_disparities: Optional[int] = None,
    min_disparity: int = 0,
    cube_mm: float = 10.0,
    mode: str = "heightmap",
    max_cubes: int = 20000,
    no_repair: bool = False,
    build_overhang: int = 2,
    release_interval: int = 1,
) -> Dict[str, Any]:
    """The whole chain: the dict of run.json (files only with out_dir)."""

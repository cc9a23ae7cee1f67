"""Real Kinect v1 depth for the composited scenes: reading libfreenect record dumps and TUM depth
PNGs, raw values to metres through the project's raw-depth model, people segmented out of a
frame, and a segment's points moved rigidly and re-projected with a z-buffer.

A folder of real data is laid out like `kinect-v1/`: `openiss-two-people/` and `openiss-office/`
(libfreenect `record` dumps: INDEX.txt naming `d-*.pgm` frames, each the 17-byte header
`P5 640 480 65535` and 640×480 little-endian uint16 raw values, 2047 = no reading) and
`tum-rgbd-depth.png` (16-bit, value / 5000 = metres, 0 = no reading). It is given as an
argument or by the environment variable BAXTER_GUARD_KINECT_DATA.

Raw values become depth only through `_core.kinect_depth_mm_from_raw`, the lookup the freenect
source applies (1/z = a − b·raw), so real frames carry the same model as live ones. Real pixels
are deprojected with the project's pinhole camera (eq. 1; the Kinect v1's 640×480, fx = fy = 525,
cx = 319.5, cy = 239.5), which defines the 3D geometry of every real point."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph
from PIL import Image

from .. import _core
from ..config import CameraConfig

KINECT_DATA_ENV = "BAXTER_GUARD_KINECT_DATA"
PEOPLE_DUMP = "openiss-two-people"
OFFICE_DUMP = "openiss-office"
TUM_DEPTH_PNG = "tum-rgbd-depth.png"
TUM_UNITS_PER_M = 5000.0
PGM_HEADER = b"P5 640 480 65535\n"
FRAME_SHAPE = (480, 640)  # (H, W) of every real frame

# People: readings nearer than PEOPLE_MAX_DEPTH_M (in the two-people dump nothing lies between
# 1.45 m and 2.55 m: people and what they sit at are in front, the room behind), grouped into
# 4-connected regions whose neighbouring readings differ by less than PEOPLE_EDGE_M (a person's
# surface is continuous, the depth jumps at its outline); each region of at least
# PEOPLE_MIN_PIXELS pixels is one person, the largest first.
PEOPLE_MAX_DEPTH_M = 1.5
PEOPLE_EDGE_M = 0.03
PEOPLE_MIN_PIXELS = 20000
MAX_FOOTPRINT_PX = 4  # the largest splat of a re-projected point (a point moved to a quarter of its depth)


def kinect_data_dir(folder: str | os.PathLike[str] | None = None) -> Path:
    """The real-data folder: `folder`, else $BAXTER_GUARD_KINECT_DATA; FileNotFoundError naming
    the variable and the path when it is unset or not a directory."""
    if folder is None:
        value = os.environ.get(KINECT_DATA_ENV)
        if not value:
            raise FileNotFoundError(
                f"real Kinect v1 depth is needed: set {KINECT_DATA_ENV} to a folder laid out like "
                f"kinect-v1/ ({PEOPLE_DUMP}/, {OFFICE_DUMP}/, {TUM_DEPTH_PNG}); it is unset"
            )
        folder = value
    path = Path(folder)
    if not path.is_dir():
        raise FileNotFoundError(
            f"real Kinect v1 depth folder {path} (from {KINECT_DATA_ENV} or the argument) does not exist"
        )
    return path


def read_pgm_raw(path: str | os.PathLike[str]) -> np.ndarray:
    """One dump frame: (480, 640) uint16 raw values; ValueError naming the file when its header or
    size is not a 640×480 fakenect frame."""
    data = Path(path).read_bytes()
    size = len(PGM_HEADER) + 2 * FRAME_SHAPE[0] * FRAME_SHAPE[1]
    if not data.startswith(PGM_HEADER) or len(data) != size:
        raise ValueError(
            f"{path}: not a fakenect depth frame (header {data[: len(PGM_HEADER)]!r}, {len(data)} bytes; "
            f"expected {PGM_HEADER!r} and {size} bytes)"
        )
    return np.frombuffer(data, dtype="<u2", offset=len(PGM_HEADER)).reshape(FRAME_SHAPE).astype(np.uint16)


def read_dump_raw(dump_dir: str | os.PathLike[str]) -> list[np.ndarray]:
    """The depth frames of a libfreenect record dump, in INDEX.txt order (raw uint16)."""
    dump_dir = Path(dump_dir)
    index = dump_dir / "INDEX.txt"
    if not index.is_file():
        raise FileNotFoundError(f"{dump_dir}: no INDEX.txt, not a libfreenect record dump")
    names = [line.strip() for line in index.read_text().splitlines() if line.startswith("d-")]
    if not names:
        raise ValueError(f"{index}: names no depth frame (d-*.pgm)")
    return [read_pgm_raw(dump_dir / name) for name in names]


def depth_mm_from_raw(raw: np.ndarray) -> np.ndarray:
    """Millimetres (uint16, 0 = no reading) of raw values, by the project's raw-depth model."""
    return _core.kinect_depth_mm_from_raw(np.asarray(raw, dtype=np.uint16))


def depth_m_from_raw(raw: np.ndarray) -> np.ndarray:
    """Metres (float64, 0 = no reading) of raw values, by the project's raw-depth model."""
    return depth_mm_from_raw(raw).astype(np.float64) / 1000.0


def requantise_depth_mm(z_m: np.ndarray) -> np.ndarray:
    """What the sensor reports (mm, 0 = no reading) for surfaces at depths `z_m`: the nearest raw
    value and back, so a real surface moved to another depth gets the raw steps of that depth."""
    return depth_mm_from_raw(_core.kinect_raw_from_depth_m(np.asarray(z_m, dtype=np.float64)))


def read_dump_depth_m(dump_dir: str | os.PathLike[str]) -> list[np.ndarray]:
    """The frames of a record dump as depth in metres (0 = no reading)."""
    return [depth_m_from_raw(raw) for raw in read_dump_raw(dump_dir)]


def read_tum_depth_m(path: str | os.PathLike[str]) -> np.ndarray:
    """A TUM RGB-D depth PNG (value / 5000 = metres, 0 = no reading) in metres, 640×480."""
    values = np.asarray(Image.open(path), dtype=np.float64)
    if values.shape != FRAME_SHAPE:
        raise ValueError(f"{path}: a TUM depth image is {FRAME_SHAPE[1]}x{FRAME_SHAPE[0]}, got shape {values.shape}")
    return values / TUM_UNITS_PER_M


def check_camera(camera: CameraConfig) -> None:
    """ValueError unless `camera` has the real frames' size."""
    if (camera.height, camera.width) != FRAME_SHAPE:
        raise ValueError(
            f"real Kinect v1 frames are {FRAME_SHAPE[1]}x{FRAME_SHAPE[0]}, the camera is {camera.width}x{camera.height}"
        )


def deproject(depth_m: np.ndarray, camera: CameraConfig) -> np.ndarray:
    """Camera-frame points (H, W, 3) of a depth image (eq. 1 through the pixel centres); NaN
    where there is no reading (0)."""
    H, W = depth_m.shape
    z = np.where(depth_m > 0, depth_m, np.nan)
    points = np.empty((H, W, 3))
    points[..., 0] = (np.arange(W)[None, :] - camera.cx) / camera.fx * z
    points[..., 1] = (np.arange(H)[:, None] - camera.cy) / camera.fy * z
    points[..., 2] = z
    return points


def segment_people(
    depth_m: np.ndarray,
    max_depth_m: float = PEOPLE_MAX_DEPTH_M,
    edge_m: float = PEOPLE_EDGE_M,
    min_pixels: int = PEOPLE_MIN_PIXELS,
) -> np.ndarray:
    """Per-pixel person index (H, W) int: 0 none, 1 the largest person, 2 the next, ... by the
    rule above (readings nearer than `max_depth_m`, 4-connected across depth steps below
    `edge_m`, regions of at least `min_pixels`)."""
    near = (depth_m > 0) & (depth_m < max_depth_m)
    index = np.arange(depth_m.size).reshape(depth_m.shape)
    right = near[:, :-1] & near[:, 1:] & (np.abs(np.diff(depth_m, axis=1)) < edge_m)
    down = near[:-1, :] & near[1:, :] & (np.abs(np.diff(depth_m, axis=0)) < edge_m)
    rows = np.concatenate([index[:, :-1][right], index[:-1, :][down]])
    cols = np.concatenate([index[:, 1:][right], index[1:, :][down]])
    graph = scipy.sparse.coo_matrix(
        (np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(depth_m.size, depth_m.size)
    )
    _, region = scipy.sparse.csgraph.connected_components(graph, directed=False)
    region = region.reshape(depth_m.shape)
    ids, counts = np.unique(region[near], return_counts=True)
    people = np.zeros(depth_m.shape, dtype=np.int32)
    for rank, i in enumerate(ids[np.argsort(-counts, kind="stable")][: np.count_nonzero(counts >= min_pixels)]):
        people[near & (region == i)] = rank + 1
    return people


def zbuffer(
    points_camera: np.ndarray, camera: CameraConfig, footprint_px: np.ndarray | int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Forward projection of camera-frame points (N, 3) with a z-buffer: (depth_m (H, W), inf
    where no point lands; index (H, W) of the point seen there, −1 where none). A point covers
    the `footprint_px`×`footprint_px` pixels (per point or one for all, 1..MAX_FOOTPRINT_PX)
    from its pixel to the right and down, so a surface brought nearer than it was recorded
    keeps no holes; where several points land, the nearest one is kept."""
    p = np.asarray(points_camera, dtype=np.float64).reshape(-1, 3)
    footprint = np.broadcast_to(np.asarray(footprint_px, dtype=np.int64), (len(p),))
    if len(p) and (footprint.min() < 1 or footprint.max() > MAX_FOOTPRINT_PX):
        raise ValueError(f"footprint_px must lie in 1..{MAX_FOOTPRINT_PX}, got {footprint.min()}..{footprint.max()}")
    H, W = camera.height, camera.width
    ahead = np.flatnonzero(p[:, 2] > 0)
    z = p[ahead, 2]
    u = np.rint(camera.fx * p[ahead, 0] / z + camera.cx).astype(np.int64)
    v = np.rint(camera.fy * p[ahead, 1] / z + camera.cy).astype(np.int64)
    pixels, points = [], []
    for dv in range(int(footprint.max(initial=1))):
        for du in range(int(footprint.max(initial=1))):
            keep = (footprint[ahead] > max(du, dv)) & (u + du >= 0) & (u + du < W) & (v + dv >= 0) & (v + dv < H)
            pixels.append((v[keep] + dv) * W + u[keep] + du)
            points.append(ahead[keep])
    pixel, point = np.concatenate(pixels), np.concatenate(points)
    order = np.lexsort((p[point, 2], pixel))  # by pixel, nearest first
    first = np.unique(pixel[order], return_index=True)[1]
    seen_pixel, seen_point = pixel[order][first], point[order][first]
    depth = np.full(H * W, np.inf)
    depth[seen_pixel] = p[seen_point, 2]
    index = np.full(H * W, -1, dtype=np.int64)
    index[seen_pixel] = seen_point
    return depth.reshape(H, W), index.reshape(H, W)


def grid_footprint(
    pixels_uv: np.ndarray, depth_m: np.ndarray, mask: np.ndarray, edge_m: float = PEOPLE_EDGE_M
) -> np.ndarray:
    """The splat (pixels, per pixel of `mask`) of a depth image's points re-projected to
    `pixels_uv` (H, W, 2): how far apart its projection lands from those of its right and lower
    neighbours on the same surface (in the mask, depth step below `edge_m`), rounded up,
    1..MAX_FOOTPRINT_PX; a surface moved nearer, or turned towards the camera, stretches."""
    spread = np.zeros(mask.shape)
    for axis in (0, 1):
        lo = [slice(None), slice(None)]
        hi = [slice(None), slice(None)]
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        lo, hi = tuple(lo), tuple(hi)
        same_surface = mask[lo] & mask[hi] & (np.abs(depth_m[hi] - depth_m[lo]) < edge_m)
        with np.errstate(invalid="ignore"):
            step = np.where(same_surface, np.abs(pixels_uv[hi] - pixels_uv[lo]).max(axis=-1), 0.0)
        spread[lo] = np.maximum(spread[lo], step)
    return np.clip(np.ceil(spread[mask] - 1e-9), 1, MAX_FOOTPRINT_PX).astype(np.int64)

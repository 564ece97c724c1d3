"""ROS ``map_server`` maps: ``map.yaml`` + PGM/PNG image <-> `OccupancyGrid`.

Semantics follow ROS ``map_server`` (``image_loader.cpp``) exactly:

* ``map.yaml`` keys: ``image`` (relative to the yaml file), ``resolution`` [m/pixel],
  ``origin`` ``[x, y, yaw]`` (world pose of the LOWER-LEFT pixel; only yaw = 0 is supported),
  ``negate`` (0/1), ``occupied_thresh``, ``free_thresh`` — all required — and optional ``mode``
  (``trinary`` default, ``scale``, ``raw``).
* Per pixel the channels are averaged (in trinary mode including an alpha channel, in scale and raw
  mode without it, as map_server does); ``p = (255 - avg) / 255`` (``avg / 255`` when negate).
  ``p > occupied_thresh`` → occupied (100), ``p < free_thresh`` → free (0), otherwise unknown (-1);
  in scale mode the in-between pixels get ``1 + 98 * (p - free) / (occ - free)`` instead (and
  unknown only where alpha is 0); in raw mode the value is the (negated) average itself, 0-100,
  larger values meaning unknown.
* Image rows run top-down, grid rows bottom-up: the image is flipped.

For the boolean grid a cell is blocked when it is occupied or unknown (scale: when
``p > occupied_thresh`` or unknown; raw: when ``value > 100 * occupied_thresh`` or unknown). Scaled
in-between cells are passable, as costmap_2d's static layer treats them (a cost, not an obstacle).
`read_ros_map_values` gives the full int8 occupancy values for anyone who wants the costs.

Images: PGM (binary P5 and ascii P2, any maxval) are read here; PNG and everything else through
Pillow (``PIL``). Palette images are converted to RGB(A) first (map_server would read palette
indices, which is never what the author meant). An image file over ``MAX_MAP_IMAGE_BYTES`` or of
more than ``MAX_MAP_CELLS`` pixels is refused from its size and header, before it is decoded.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fsm.config.errors import ConfigError
from fsm.config.limits import MAX_MAP_CELLS, MAX_MAP_IMAGE_BYTES
from fsm.config.yaml_fields import describe
from fsm.config.yaml_source import load_yaml
from sim.maps.occupancy_grid import OccupancyGrid

MODES = ("trinary", "scale", "raw")
REQUIRED_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")

# What map_saver writes for a trinary map.
PGM_OCCUPIED = 0
PGM_FREE = 254
PGM_UNKNOWN = 205
SAVE_OCCUPIED_THRESH = 0.65
SAVE_FREE_THRESH = 0.196


# --- YAML helpers (shared by floor_plan and map_loader) ------------------------------------------
def read_yaml_file(path: Path) -> Any:
    """Load a YAML file, line-aware (``fsm.config.yaml_source.load_yaml``). Missing, unreadable or
    malformed files raise a one-line `ConfigError` naming the file."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("file not found", file=str(path))
    try:
        return load_yaml(path)
    except ConfigError:
        raise
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise ConfigError(f"not readable YAML ({_one_line(exc)})", file=str(path)) from exc


def line_of(node: Any, key: Any = None) -> int | None:
    """Source line of a mapping key / sequence item / node when the loader recorded it."""
    try:
        if key is None:
            return getattr(node, "line", None)
        line: int  # YamlList.item_line / YamlMap.key_line
        if isinstance(node, list) and isinstance(key, int) and hasattr(node, "item_line"):
            line = node.item_line(key)
        elif hasattr(node, "key_line"):
            line = node.key_line(key)
        else:
            return getattr(node, "line", None)
        return line
    except (KeyError, IndexError, AttributeError, TypeError):
        return None


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def check_map_cells(width: int, height: int, file: str, field: str = "image") -> None:
    """Refuse a map of more than `MAX_MAP_CELLS` cells (one line, before anything is allocated)."""
    if width * height > MAX_MAP_CELLS:
        raise ConfigError(f"map of {width} x {height} cells is larger than the limit of "
                          f"{MAX_MAP_CELLS / 1e6:g} M cells", file=file, field=field)


def _number(doc: dict[str, Any], key: str, file: str) -> float:
    value = doc[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"must be a finite number, got {describe(value)}", file=file,
                          line=line_of(doc, key), field=key)
    return float(value)


# --- map.yaml -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class RosMapMeta:
    """The parsed contents of a ``map.yaml``."""

    yaml_path: Path
    image_path: Path
    resolution_m: float
    origin_x_m: float
    origin_y_m: float
    negate: bool
    occupied_thresh: float
    free_thresh: float
    mode: str


def read_map_yaml(yaml_path: str | Path) -> RosMapMeta:
    """Parse and validate a ``map.yaml``; every problem is a one-line `ConfigError`."""
    yaml_path = Path(yaml_path)
    file = str(yaml_path)
    doc = read_yaml_file(yaml_path)
    if not isinstance(doc, dict):
        raise ConfigError("a map yaml must be a mapping with keys " + ", ".join(REQUIRED_KEYS),
                          file=file)
    for key in REQUIRED_KEYS:
        if key not in doc:
            raise ConfigError("missing required key", file=file, field=key)
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise ConfigError(f"must be an image file name, got {describe(image)}", file=file,
                          line=line_of(doc, "image"), field="image")
    resolution = _number(doc, "resolution", file)
    if resolution <= 0:
        raise ConfigError(f"must be > 0 m/pixel, got {resolution}", file=file,
                          line=line_of(doc, "resolution"), field="resolution")
    origin = doc["origin"]
    if (not isinstance(origin, (list, tuple)) or len(origin) != 3
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                   for v in origin)):
        raise ConfigError(f"must be [x, y, yaw] (three numbers), got {describe(origin)}", file=file,
                          line=line_of(doc, "origin"), field="origin")
    if abs(float(origin[2])) > 1e-9:
        raise ConfigError(f"yaw {describe(origin[2])} is not supported; only 0 (an axis-aligned map)",
                          file=file, line=line_of(doc, "origin"), field="origin")
    negate = doc["negate"]
    if negate not in (0, 1) or (not isinstance(negate, (bool, int))):
        raise ConfigError(f"must be 0 or 1, got {describe(negate)}", file=file,
                          line=line_of(doc, "negate"), field="negate")
    occ = _number(doc, "occupied_thresh", file)
    free = _number(doc, "free_thresh", file)
    for key, val in (("occupied_thresh", occ), ("free_thresh", free)):
        if not 0.0 <= val <= 1.0:
            raise ConfigError(f"must lie in [0, 1], got {val}", file=file,
                              line=line_of(doc, key), field=key)
    if free > occ:
        raise ConfigError(f"free_thresh {free} is above occupied_thresh {occ}", file=file,
                          line=line_of(doc, "free_thresh"), field="free_thresh")
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise ConfigError(f"must be one of {', '.join(MODES)}, got {describe(mode)}", file=file,
                          line=line_of(doc, "mode"), field="mode")
    if mode == "scale" and occ <= free:
        raise ConfigError("scale mode needs occupied_thresh > free_thresh", file=file,
                          line=line_of(doc, "occupied_thresh"), field="occupied_thresh")
    image_path = Path(image) if Path(image).is_absolute() else yaml_path.parent / image
    return RosMapMeta(yaml_path, image_path, resolution, float(origin[0]), float(origin[1]),
                      bool(negate), occ, free, mode)


# --- images -------------------------------------------------------------------------------------
_PGM_TOKEN = re.compile(rb"(?:\s|#[^\n\r]*[\n\r]?)*([^\s#]+)")


def _read_pgm(data: bytes, file: str) -> np.ndarray:
    """P5/P2 PGM bytes → uint8 array [row, col] (rows top-down), scaled to 0-255."""
    magic = data[:2]
    pos = 2
    header: list[int] = []
    while len(header) < 3:
        m = _PGM_TOKEN.match(data, pos)
        if m is None:
            raise ConfigError("truncated PGM header", file=file, field="image")
        try:
            header.append(int(m.group(1)))
        except ValueError as exc:
            raise ConfigError(f"bad PGM header token {m.group(1)[:20]!r}", file=file,
                              field="image") from exc
        pos = m.end()
    width, height, maxval = header
    if width <= 0 or height <= 0 or not 0 < maxval < 65536:
        raise ConfigError(f"bad PGM size/maxval {width}x{height}/{maxval}", file=file, field="image")
    check_map_cells(width, height, file)
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte after maxval
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype(np.uint8)
        need = width * height * dtype.itemsize
        raw = data[pos:pos + need]
        if len(raw) < need:
            raise ConfigError(f"PGM pixel data truncated ({len(raw)} of {need} bytes)", file=file,
                              field="image")
        pixels = np.frombuffer(raw, dtype=dtype).reshape(height, width).astype(np.float64)
    else:
        body = re.sub(rb"#[^\n\r]*", b" ", data[pos:])
        try:
            values = np.array(body.split()[:width * height], dtype=np.float64)
        except ValueError as exc:
            raise ConfigError("bad ascii PGM pixel value", file=file, field="image") from exc
        if values.size < width * height:
            raise ConfigError(f"PGM pixel data truncated ({values.size} of {width * height})",
                              file=file, field="image")
        pixels = values.reshape(height, width)
    if np.any(pixels > maxval):
        raise ConfigError(f"PGM pixel above maxval {maxval}", file=file, field="image")
    if maxval != 255:
        pixels = np.round(pixels * (255.0 / maxval))
    return pixels.astype(np.uint8)


def read_image_channels(image_path: Path, file: str) -> tuple[np.ndarray, bool]:
    """The image as uint8 ``[row, col, channel]`` (rows top-down) and whether the last channel is
    alpha. Raises `ConfigError` (field ``image``) when missing or unreadable."""
    if not image_path.is_file():
        raise ConfigError(f"image file {str(image_path)!r} not found", file=file, field="image")
    try:
        size = image_path.stat().st_size
        if size > MAX_MAP_IMAGE_BYTES:
            raise ConfigError(f"image {str(image_path)!r} is {size / 2**20:.0f} MiB, larger than the "
                              f"limit of {MAX_MAP_IMAGE_BYTES // 2**20} MiB", file=file, field="image")
        data = image_path.read_bytes()
    except OSError as exc:
        raise ConfigError(f"cannot read image {str(image_path)!r} ({_one_line(exc)})", file=file,
                          field="image") from exc
    if data[:2] in (b"P5", b"P2"):
        return _read_pgm(data, file)[:, :, None], False
    try:
        from PIL import Image, UnidentifiedImageError
    except ImportError as exc:  # pragma: no cover - Pillow ships with matplotlib
        raise ConfigError(f"reading {image_path.suffix or 'this'} images needs Pillow; use a PGM",
                          file=file, field="image") from exc
    try:
        with warnings.catch_warnings():  # our own limit decides, in one line (Pillow warns > 89 M)
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            opened = Image.open(image_path)
    except Image.DecompressionBombError:
        raise ConfigError(f"image {str(image_path)!r} is larger than the limit of "
                          f"{MAX_MAP_CELLS / 1e6:g} M cells", file=file, field="image") from None
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise ConfigError(f"cannot decode image {str(image_path)!r} ({_one_line(exc)})", file=file,
                          field="image") from None
    try:
        with opened:
            check_map_cells(*opened.size, file)  # from the header, before Pillow decodes anything
            opened.load()
            img: Image.Image = opened
            mode = img.mode
            if mode == "P":
                img = img.convert("RGBA" if "transparency" in img.info else "RGB")
            elif mode in ("1", "I", "I;16", "I;16B", "I;16L", "F"):
                if mode in ("I", "I;16", "I;16B", "I;16L", "F"):
                    arr = np.asarray(img, dtype=np.float64)
                    top = 65535.0 if arr.max(initial=0) > 255 else 255.0
                    return np.round(arr * 255.0 / top).astype(np.uint8)[:, :, None], False
                img = img.convert("L")
            elif mode not in ("L", "LA", "RGB", "RGBA"):
                img = img.convert("RGBA" if "A" in mode else "RGB")
            arr = np.asarray(img, dtype=np.uint8)
            has_alpha = img.mode in ("LA", "RGBA")
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise ConfigError(f"cannot decode image {str(image_path)!r} ({_one_line(exc)})", file=file,
                          field="image") from exc
    if arr.ndim == 2:
        arr = arr[:, :, None]
    return arr, has_alpha


def read_ros_map_values(yaml_path: str | Path) -> tuple[np.ndarray, RosMapMeta]:
    """The map's occupancy values as int8 ``[iy, ix]`` (row 0 at the bottom): -1 unknown,
    0 free, 100 occupied, 1-99 scaled (scale mode) or raw values (raw mode)."""
    meta = read_map_yaml(yaml_path)
    file = str(meta.yaml_path)
    channels, has_alpha = read_image_channels(meta.image_path, file)
    if channels.shape[0] == 0 or channels.shape[1] == 0:
        raise ConfigError("image is empty", file=file, field="image")
    n_channels = channels.shape[2]
    chans = channels.astype(np.float64)
    if meta.mode == "trinary" or not has_alpha:
        avg = chans.mean(axis=2)
    else:
        avg = chans[:, :, :n_channels - 1].mean(axis=2)
    alpha = chans[:, :, -1] if n_channels > 1 else np.full(avg.shape, 255.0)
    if meta.negate:
        avg = 255.0 - avg
    if meta.mode == "raw":
        values = np.where(avg > 100, -1, np.floor(avg)).astype(np.int16)
    else:
        occ = (255.0 - avg) / 255.0
        values = np.full(avg.shape, -1, dtype=np.int16)
        is_occ = occ > meta.occupied_thresh
        is_free = occ < meta.free_thresh
        values[is_occ] = 100
        values[is_free] = 0
        if meta.mode == "scale":
            mid = ~is_occ & ~is_free & (alpha >= 1.0)
            ratio = (occ[mid] - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh)
            values[mid] = (1 + 98 * ratio).astype(np.int16)  # map_server truncates
    return np.ascontiguousarray(values[::-1].astype(np.int8)), meta


def load_ros_map(yaml_path: str | Path, *, despeckle: int = 0) -> OccupancyGrid:
    """Load a ROS map (``map.yaml`` + image) as a boolean `OccupancyGrid` (unknown = blocked).

    ``despeckle`` > 0 removes occupied 8-connected blobs of fewer cells than that (SLAM speckle);
    off by default, the planner tolerates speckle anyway."""
    values, meta = read_ros_map_values(yaml_path)
    if meta.mode == "raw":
        blocked = (values < 0) | (values > 100.0 * meta.occupied_thresh)
    else:
        blocked = (values < 0) | (values == 100)
    grid = OccupancyGrid(blocked, meta.resolution_m, meta.origin_x_m, meta.origin_y_m)
    if despeckle > 0:
        grid = grid.despeckled(int(despeckle))
    return grid


# --- save ---------------------------------------------------------------------------------------
def encode_pgm(grid: OccupancyGrid) -> bytes:
    """The grid as a trinary binary PGM (0 occupied, 254 free), image rows top-down."""
    pixels = np.where(grid.occupied[::-1], PGM_OCCUPIED, PGM_FREE).astype(np.uint8)
    header = f"P5\n# hospital-fleet occupancy grid, {grid.resolution_m} m/pixel\n" \
             f"{grid.nx} {grid.ny}\n255\n".encode("ascii")
    return header + pixels.tobytes()


def map_yaml_text(grid: OccupancyGrid, image_name: str) -> str:
    """The ``map.yaml`` text map_saver would write for this grid."""
    def num(v: float) -> str:
        return repr(float(round(v, 9)))
    return (f"image: {image_name}\n"
            f"mode: trinary\n"
            f"resolution: {num(grid.resolution_m)}\n"
            f"origin: [{num(grid.origin_x_m)}, {num(grid.origin_y_m)}, 0.0]\n"
            f"negate: 0\n"
            f"occupied_thresh: {SAVE_OCCUPIED_THRESH}\n"
            f"free_thresh: {SAVE_FREE_THRESH}\n")


def save_ros_map(grid: OccupancyGrid, yaml_path: str | Path, image_name: str = "map.pgm") -> Path:
    """Write ``yaml_path`` and the trinary PGM ``image_name`` beside it; returns the yaml path."""
    yaml_path = Path(yaml_path)
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    (yaml_path.parent / image_name).write_bytes(encode_pgm(grid))
    yaml_path.write_text(map_yaml_text(grid, image_name), encoding="utf-8")
    return yaml_path

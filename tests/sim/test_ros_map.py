"""ROS map_server maps: semantics of map.yaml + PGM/PNG, orientation, errors, save round trip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fsm.config.errors import ConfigError
from sim.maps.occupancy_grid import OccupancyGrid
from sim.maps.ros_map import load_ros_map, read_ros_map_values, save_ros_map

BASE_YAML = {
    "image": "map.pgm", "resolution": 0.5, "origin": "[-2.0, 5.0, 0.0]", "negate": 0,
    "occupied_thresh": 0.65, "free_thresh": 0.196,
}


def write_pgm(path: Path, pixels: np.ndarray, ascii_: bool = False) -> None:
    h, w = pixels.shape
    if ascii_:
        body = "\n".join(" ".join(str(int(v)) for v in row) for row in pixels)
        path.write_text(f"P2\n# a comment\n{w} {h}\n255\n{body}\n")
    else:
        path.write_bytes(f"P5\n# made by a test\n{w} {h}\n255\n".encode() +
                         pixels.astype(np.uint8).tobytes())


def write_yaml(path: Path, **overrides) -> Path:
    keys = {**BASE_YAML, **overrides}
    lines = [f"{k}: {v}" for k, v in keys.items() if v is not None]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def corner_map(tmp_path: Path) -> Path:
    """A 4 x 3 image, free except the image's top-left pixel (black)."""
    px = np.full((3, 4), 254)
    px[0, 0] = 0
    write_pgm(tmp_path / "map.pgm", px)
    return write_yaml(tmp_path / "map.yaml")


def test_orientation_top_left_pixel_is_world_top_left(corner_map: Path) -> None:
    grid = load_ros_map(corner_map)
    assert grid.shape == (3, 4)
    assert grid.resolution_m == 0.5
    assert (grid.origin_x_m, grid.origin_y_m) == (-2.0, 5.0)
    assert grid.occupied[2, 0] and grid.occupied.sum() == 1  # top row of the map = last row
    assert not grid.is_free(-1.75, 6.25)  # world top-left cell: x in [-2, -1.5), y in [6, 6.5)
    assert grid.is_free(-1.75, 5.25)  # bottom-left is free
    assert grid.is_free(-0.25, 6.25)


def test_ascii_pgm(tmp_path: Path) -> None:
    px = np.full((3, 4), 254)
    px[0, 0] = 0
    write_pgm(tmp_path / "map.pgm", px, ascii_=True)
    grid = load_ros_map(write_yaml(tmp_path / "map.yaml"))
    assert grid.occupied[2, 0] and grid.occupied.sum() == 1


def test_negate(tmp_path: Path) -> None:
    px = np.full((3, 4), 254)
    px[0, 0] = 0
    write_pgm(tmp_path / "map.pgm", px)
    grid = load_ros_map(write_yaml(tmp_path / "map.yaml", negate=1))
    assert not grid.occupied[2, 0] and grid.occupied.sum() == 11


def test_thresholds_and_unknown_is_blocked(tmp_path: Path) -> None:
    # p = (255 - v) / 255: 254 -> 0.004 free, 205 -> 0.196 unknown (not < 0.196), 100 -> 0.61
    # unknown, 80 -> 0.686 occupied
    px = np.array([[254, 205, 100, 80]])
    write_pgm(tmp_path / "map.pgm", px)
    values, _ = read_ros_map_values(write_yaml(tmp_path / "map.yaml"))
    assert values.tolist() == [[0, -1, -1, 100]]
    assert load_ros_map(tmp_path / "map.yaml").occupied.tolist() == [[False, True, True, True]]
    values, _ = read_ros_map_values(write_yaml(tmp_path / "map.yaml", free_thresh=0.25,
                                               occupied_thresh=0.6))
    assert values.tolist() == [[0, 0, 100, 100]]


def test_mode_scale(tmp_path: Path) -> None:
    px = np.array([[254, 150, 0]])  # p = 0.004, 0.4118, 1.0
    write_pgm(tmp_path / "map.pgm", px)
    values, _ = read_ros_map_values(write_yaml(tmp_path / "map.yaml", mode="scale"))
    expected_mid = int(1 + 98 * ((105 / 255) - 0.196) / (0.65 - 0.196))
    assert values.tolist() == [[0, expected_mid, 100]]
    # scaled cells are a cost, not an obstacle
    assert load_ros_map(tmp_path / "map.yaml").occupied.tolist() == [[False, False, True]]


def test_mode_raw(tmp_path: Path) -> None:
    px = np.array([[0, 30, 100, 255]])
    write_pgm(tmp_path / "map.pgm", px)
    values, _ = read_ros_map_values(write_yaml(tmp_path / "map.yaml", mode="raw"))
    assert values.tolist() == [[0, 30, 100, -1]]
    assert load_ros_map(tmp_path / "map.yaml").occupied.tolist() == [[False, False, True, True]]


def test_png_rgb_and_alpha(tmp_path: Path) -> None:
    from PIL import Image

    rgb = np.full((2, 3, 3), 254, dtype=np.uint8)
    rgb[0, 0] = (0, 0, 0)
    rgb[1, 2] = (254, 254, 0)  # average 169 -> p = 0.337 -> unknown
    Image.fromarray(rgb, "RGB").save(tmp_path / "map.png")
    grid = load_ros_map(write_yaml(tmp_path / "map.yaml", image="map.png"))
    assert grid.occupied.tolist() == [[False, False, True], [True, False, False]]
    # trinary mode averages the alpha channel in too (as map_server does)
    rgba = np.full((1, 2, 4), 254, dtype=np.uint8)
    rgba[0, 1, 3] = 0  # transparent white: average 190 -> p = 0.25 -> unknown
    Image.fromarray(rgba, "RGBA").save(tmp_path / "alpha.png")
    values, _ = read_ros_map_values(write_yaml(tmp_path / "map.yaml", image="alpha.png"))
    assert values.tolist() == [[0, -1]]


def test_save_round_trip(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    occ = rng.random((7, 11)) < 0.3
    grid = OccupancyGrid(occ, 0.05, -3.25, 1.5)
    path = save_ros_map(grid, tmp_path / "out" / "m.yaml", image_name="m.pgm")
    assert (tmp_path / "out" / "m.pgm").read_bytes()[:2] == b"P5"
    back = load_ros_map(path)
    assert np.array_equal(back.occupied, occ)
    assert (back.resolution_m, back.origin_x_m, back.origin_y_m) == (0.05, -3.25, 1.5)


@pytest.mark.parametrize("overrides, field", [
    ({"image": None}, "image"),
    ({"resolution": None}, "resolution"),
    ({"origin": None}, "origin"),
    ({"negate": None}, "negate"),
    ({"occupied_thresh": None}, "occupied_thresh"),
    ({"free_thresh": None}, "free_thresh"),
    ({"resolution": "fine"}, "resolution"),
    ({"resolution": -0.1}, "resolution"),
    ({"origin": "[1.0, 2.0]"}, "origin"),
    ({"origin": "[0.0, 0.0, 0.5]"}, "origin"),
    ({"negate": 2}, "negate"),
    ({"occupied_thresh": 1.5}, "occupied_thresh"),
    ({"free_thresh": 0.9}, "free_thresh"),
    ({"mode": "fancy"}, "mode"),
    ({"image": "missing.pgm"}, "image"),
])
def test_bad_yaml_names_file_and_field(corner_map: Path, overrides: dict, field: str) -> None:
    path = write_yaml(corner_map, **overrides)
    with pytest.raises(ConfigError) as err:
        load_ros_map(path)
    message = str(err.value)
    assert str(path) in message and field in message and "\n" not in message


def test_unreadable_image(tmp_path: Path) -> None:
    (tmp_path / "map.pgm").write_bytes(b"P5\n4 3\n255\n\x00")  # truncated
    with pytest.raises(ConfigError, match=r"image.*truncated"):
        load_ros_map(write_yaml(tmp_path / "map.yaml"))
    (tmp_path / "junk.png").write_bytes(b"not an image at all")
    with pytest.raises(ConfigError, match="image"):
        load_ros_map(write_yaml(tmp_path / "map.yaml", image="junk.png"))


def test_not_yaml_or_not_a_mapping(tmp_path: Path) -> None:
    bad = tmp_path / "map.yaml"
    bad.write_text("image: [unclosed\n")
    with pytest.raises(ConfigError, match=r"map\.yaml"):
        load_ros_map(bad)
    bad.write_text("- just\n- a list\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_ros_map(bad)
    with pytest.raises(ConfigError, match="not found"):
        load_ros_map(tmp_path / "nope.yaml")


# ---------------------------------------------------------------------------------- size limits

def _png_header(width: int, height: int) -> bytes:
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(b"\x00" * 1001)) + chunk(b"IEND", b""))


@pytest.mark.parametrize(("name", "data"), [
    ("big.pgm", b"P5\n20000 20000\n255\n" + b"\xfe" * 64),  # refused from the header
    ("big.png", _png_header(20000, 20000)),  # Pillow's decompression-bomb limit, said our way
    ("wide.png", _png_header(100_000, 1_001)),  # 100.1 M: under Pillow's limit, over ours
])
def test_a_map_image_over_the_cell_limit_is_refused_before_decoding(tmp_path, name, data) -> None:
    from sim.maps.ros_map import read_image_channels

    (tmp_path / name).write_bytes(data)
    with pytest.raises(ConfigError, match=r"m\.yaml: image: .*larger than the limit of 100 M cells"):
        read_image_channels(tmp_path / name, "m.yaml")

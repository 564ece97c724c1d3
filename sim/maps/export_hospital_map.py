"""Regenerate the bundled hospital's ROS map export from its vector floor plan.

    python -m sim.maps.export_hospital_map            # rewrite resources/maps/hospital/map.{yaml,pgm}
    python -m sim.maps.export_hospital_map --check    # exit 1 if the committed export is stale
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sim.maps.floor_plan import load_floor_plan
from sim.maps.map_loader import FLOOR_PLAN_FILE, RASTER_RESOLUTION_M, ROS_MAP_FILE, bundled_map_dir
from sim.maps.ros_map import encode_pgm, map_yaml_text, save_ros_map

IMAGE_NAME = "map.pgm"


def export_map(name: str = "hospital", out_dir: Path | None = None) -> Path:
    """Rasterise bundled map ``name``'s floor plan at 0.05 m and write map.yaml + map.pgm into
    ``out_dir`` (default: the bundled map's directory); returns the yaml path."""
    directory = bundled_map_dir(name)
    grid = load_floor_plan(directory / FLOOR_PLAN_FILE).rasterise(RASTER_RESOLUTION_M)
    return save_ros_map(grid, (out_dir or directory) / ROS_MAP_FILE, IMAGE_NAME)


def export_is_current(name: str = "hospital") -> bool:
    """True when the committed map.yaml + map.pgm are byte-identical to a fresh export."""
    directory = bundled_map_dir(name)
    grid = load_floor_plan(directory / FLOOR_PLAN_FILE).rasterise(RASTER_RESOLUTION_M)
    yaml_path, pgm_path = directory / ROS_MAP_FILE, directory / IMAGE_NAME
    return (yaml_path.is_file() and pgm_path.is_file()
            and yaml_path.read_text(encoding="utf-8") == map_yaml_text(grid, IMAGE_NAME)
            and pgm_path.read_bytes() == encode_pgm(grid))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="hospital", help="bundled map name (default hospital)")
    parser.add_argument("--check", action="store_true", help="only check the export is current")
    parser.add_argument("--out-dir", type=Path, default=None, help="write here instead")
    args = parser.parse_args(argv)
    if args.check:
        ok = export_is_current(args.map)
        print("export is current" if ok else "export is STALE: run python -m sim.maps.export_hospital_map")
        return 0 if ok else 1
    print(export_map(args.map, args.out_dir))
    return 0


if __name__ == "__main__":
    sys.exit(main())

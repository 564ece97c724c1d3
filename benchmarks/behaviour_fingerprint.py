"""Hash what runs produce, to show that a change is behaviour-neutral.

Runs a fixed set of scenarios through `hospital-fleet simulate` (the paper on two seeds, a head-on
encounter, an idle robot making way, 30 robots) and prints, as JSON, the SHA-256 of each run's
events.jsonl and of its summary.json without the wall-clock fields. Run it before and after a
restructure: identical hashes mean identical behaviour.

    python benchmarks/behaviour_fingerprint.py [--out DIR] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

Y = 19.25  # the bundled hospital's north corridor centre line [m]
CORRIDOR_STATIONS = [
    {"id": "north_west_end", "x": 13.0, "y": Y, "name": "North corridor, west end"},
    {"id": "north_east_end", "x": 46.5, "y": Y, "name": "North corridor, east end"},
]
WALL_FIELDS = ("wall_time_s", "real_time_factor")


def _robot(name: str, model: str, x: float, y: float, yaw: float) -> dict:
    return {"name": name, "model": model, "start": {"x": x, "y": y, "yaw": yaw}}


def scenarios(directory: Path) -> dict[str, tuple[str, list[str]]]:
    """name -> (scenario path or bundled name, extra simulate arguments)."""
    head_on = {"name": "fingerprint-head-on", "map": "hospital", "stations": CORRIDOR_STATIONS,
               "robots": [_robot("east", "tiago_base", 14.0, Y, 0.0), _robot("west", "tiago_base", 40.0, Y, math.pi)],
               "tasks": [
                   {"robot": "east", "goal": "north_east_end", "priority": 8, "task_type": "delivery", "at": 0.0},
                   {"robot": "west", "goal": "north_west_end", "priority": 3, "task_type": "delivery", "at": 0.0}],
               "options": {"max_sim_time": 240}}
    make_way = {"name": "fingerprint-make-way", "map": "hospital", "stations": CORRIDOR_STATIONS,
                "robots": [_robot("busy", "tiago_base", 14.0, Y, 0.0),
                           _robot("parked", "ridgeback", 27.0, Y, math.pi / 2)],
                "tasks": [
                    {"robot": "busy", "goal": "north_east_end", "priority": 5, "task_type": "delivery", "at": 0.0}],
                "options": {"max_sim_time": 240}}
    out = {"paper": ("paper", []), "paper-seed3": ("paper", ["--seed", "3"])}
    for name, data in (("head-on", head_on), ("make-way", make_way)):
        path = directory / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        out[name] = (str(path), [])
    from sim_performance import fleet_scenario_data  # the 30-robot scenario of the speed benchmark

    path = directory / "fleet-30.yaml"
    data = fleet_scenario_data(30, seed=1)
    data["options"]["max_sim_time"] = 120
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    out["fleet-30"] = (str(path), [])
    return out


def fingerprint(out_dir: Path) -> dict[str, str]:
    summary = json.loads((out_dir / "summary.json").read_text(encoding="utf-8"))
    for field in WALL_FIELDS:
        summary.pop(field, None)
    events = (out_dir / "events.jsonl").read_bytes()
    return {"events_sha256": hashlib.sha256(events).hexdigest()[:16],
            "summary_sha256": hashlib.sha256(json.dumps(summary, sort_keys=True).encode()).hexdigest()[:16],
            "events": events.count(b"\n")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="keep the runs' outputs here")
    ap.add_argument("--only", nargs="*", default=None, help="run only these fingerprints")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        base = args.out or Path(tmp)
        base.mkdir(parents=True, exist_ok=True)
        result = {}
        for name, (scenario, extra) in scenarios(base).items():
            if args.only and name not in args.only:
                continue
            run_dir = base / name
            print(f"fingerprint: running {name} ...", file=sys.stderr, flush=True)
            proc = subprocess.run([sys.executable, "-m", "hospital_fleet", "simulate", scenario, "--out",
                                   str(run_dir), "--quiet", *extra], check=False, cwd=ROOT, stdout=subprocess.DEVNULL)
            if proc.returncode not in (0, 3):  # 3: ran out of sim time, still a fingerprint
                print(f"fingerprint: {name} failed with exit {proc.returncode}", file=sys.stderr)
                return 1
            result[name] = fingerprint(run_dir)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

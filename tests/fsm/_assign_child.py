"""Child process for test_durability: assign tasks in a loop on a task store file, printing each
returned id (flushed) once `assign` has returned, until killed or `--count` is reached."""

from __future__ import annotations

import argparse
import sys

from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("db")
    parser.add_argument("--count", type=int, default=100_000)
    args = parser.parse_args()
    config = FleetConfig({"lab": Station("lab", 0.0, 0.0, None, "Lab")},
                         {"r1": RobotSpec("r1", "tiago_base", "lab"),
                          "r2": RobotSpec("r2", "tiago_base", "lab")},
                         ("delivery",))
    manager = TaskManager(config, TaskStore(args.db), clock=lambda: 0.0, operator="child")
    print("ready", flush=True)
    for i in range(args.count):
        task = manager.assign("r1" if i % 2 else "r2", "lab", i % 10, "delivery")
        sys.stdout.write(f"{task.id}\n")
        sys.stdout.flush()
    manager.close()


if __name__ == "__main__":
    main()

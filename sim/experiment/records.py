"""The experiment's records: what one run measured, one task in it, and one row of runs.csv.

* `TaskRecord` -- one task as a run saw it (times, path, give-way entries during the task);
* `RunRecord`  -- one simulation (or, for free flow, one seed's per-robot simulations merged): its
  status, its tasks, its counters and, for the first seed, its trajectory; filled step by step;
* `TaskRow`    -- one row of runs.csv: a `TaskRecord` with its run's columns and its ratios to free flow.

Each has one `to_row()`: plain data for runs.csv and summary.json. Records cross from worker
processes to the parent pickled (they are plain dataclasses), so nothing parses them back.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from sim.world.scenario import ScheduledTask


class RunStatus(enum.StrEnum):
    """How a run ended; a `str`, so the CSV and JSON keep these words."""

    FINISHED = "finished"
    TIMEOUT = "timeout"  # max sim time or the wall-clock limit reached unfinished
    CRASHED = "crashed"  # raised, or its worker died


NOT_RUN = "not_run"
"""The task status of a scenario task a run never released (it crashed, or ended first)."""

# runs.csv: the documented leading columns, then extras.
CSV_COLUMNS = ("condition", "seed", "robot", "task_id", "priority", "status", "task_time_s", "arrival_time_s",
               "path_length_m", "yields", "passes", "robot_collisions")
CSV_EXTRA_COLUMNS = ("task_index", "goal", "task_type", "run_status", "released_s", "started_s", "arrived_s",
                     "finished_s", "task_yields", "task_passes", "after_unfinished_task", "time_ratio_to_free_flow",
                     "path_ratio_to_free_flow", "longest_stand_s", "reason")


@dataclass(frozen=True)
class TaskRecord:
    """One task of one run. Times are sim seconds [s]; None where the task never got there."""

    task_id: int | None  # None: a scenario task the run never released (status NOT_RUN)
    task_index: int | None  # the task's index in the scenario: the key for matching with free flow
    robot: str
    goal: str
    task_type: str
    priority: int
    status: str  # a TaskStatus value, or NOT_RUN
    reason: str | None
    released_s: float | None = None
    started_s: float | None = None
    arrived_s: float | None = None
    finished_s: float | None = None
    task_time_s: float | None = None  # finished - started, completed tasks only
    arrival_time_s: float | None = None  # arrived - started
    path_length_m: float | None = None  # driven while this was the robot's current task [m]
    task_yields: int | None = None  # YIELD entries of the robot during the task
    task_passes: int | None = None  # PASS entries of the robot during the task
    start_pose: tuple[float, float, float] | None = None  # (x [m], y [m], yaw [rad]) when the task started
    longest_stand_s: float | None = None  # under way without getting nearer its station, at most [s]

    @classmethod
    def not_run(cls, index: int, scheduled: ScheduledTask, reason: str | None) -> TaskRecord:
        """Scenario task `index` (`scheduled`) that the run never released."""
        return cls(task_id=None, task_index=index, robot=scheduled.robot, goal=scheduled.goal,
                   task_type=scheduled.task_type, priority=scheduled.priority, status=NOT_RUN, reason=reason)

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def to_row(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class GiveWayMark:
    """Where a robot entered YIELD or PASS on the trajectory plot (position interpolated) [m]."""

    t_s: float
    robot: str
    state: str
    other: str | None
    x_m: float
    y_m: float

    def to_row(self) -> dict[str, Any]:
        return {"t": self.t_s, "robot": self.robot, "state": self.state, "other": self.other, "x_m": self.x_m,
                "y_m": self.y_m}


@dataclass(frozen=True)
class Trajectory:
    """Poses sampled during one run: times [s], and x, y [m] per robot at those times."""

    t_s: list[float]
    x_m: dict[str, list[float]]
    y_m: dict[str, list[float]]
    marks: tuple[GiveWayMark, ...] = ()

    def to_row(self) -> dict[str, Any]:
        """trajectories.json's entry (without the seed)."""
        return {"t": self.t_s, "x": self.x_m, "y": self.y_m, "marks": [m.to_row() for m in self.marks]}


@dataclass
class RunRecord:
    """One simulation, or one seed of free flow merged over its per-robot simulations."""

    condition: str
    seed: int
    robot: str | None = None  # free_flow before merging: the one robot on the map
    status: RunStatus = RunStatus.CRASHED  # until the run says otherwise
    reason: str | None = None
    tasks: list[TaskRecord] = field(default_factory=list)
    sim_time_s: float | None = None
    wall_time_s: float | None = None
    robot_collisions: int = 0
    wall_collisions: int = 0
    rejected: list[str] = field(default_factory=list)  # why each refused scenario task was refused
    yields: dict[str, int] = field(default_factory=dict)  # per robot, the whole run
    passes: dict[str, int] = field(default_factory=dict)
    trajectory: Trajectory | None = None
    traceback: str | None = None  # a crashed run's, for debugging

    @property
    def failed(self) -> bool:
        return self.status != RunStatus.FINISHED

    def fail(self, status: RunStatus, reason: str) -> None:
        self.status, self.reason = status, reason

    def to_row(self) -> dict[str, Any]:
        """summary.json's `runs` entry."""
        return {"condition": self.condition, "seed": self.seed, "status": self.status, "reason": self.reason,
                "sim_time_s": self.sim_time_s, "wall_time_s": self.wall_time_s,
                "robot_collisions": self.robot_collisions, "wall_collisions": self.wall_collisions,
                "tasks": len(self.tasks), "tasks_completed": sum(t.completed for t in self.tasks)}


@dataclass(frozen=True)
class TaskRow:
    """One row of runs.csv: `task` in `run`, compared with its free-flow counterpart."""

    condition: str
    seed: int
    task: TaskRecord
    yields: int | None  # the task's robot, the whole run
    passes: int | None
    robot_collisions: int | None  # the run's; None for a crashed run
    run_status: str
    after_unfinished_task: int  # 1: an earlier task of the robot failed or was cancelled: no ratio
    time_ratio_to_free_flow: float | None
    path_ratio_to_free_flow: float | None

    def to_row(self) -> dict[str, Any]:
        """The CSV row: every column of CSV_COLUMNS + CSV_EXTRA_COLUMNS, in that order."""
        values = self.task.to_row() | {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                                       if f.name != "task"}
        return {k: values[k] for k in CSV_COLUMNS + CSV_EXTRA_COLUMNS}

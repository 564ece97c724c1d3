"""What a run measured, in one object: distances, time per state, give-way counts, contacts.

The engine's metrics stage updates it after every physics step; `sim.engine.metrics` (summary.json),
the experiment and the benchmarks read it, and nothing else of the engine.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from fsm.robot_states import RobotState
from sim.motion.navigation import PROGRESS_STEP_M

STAND_GAP_S = 0.5  # a robot not seen under way this long was not (at its station, paused) [s]


@dataclass
class RunMetrics:
    """Everything counted during one run, keyed by robot name or task id."""

    robot_names: tuple[str, ...]
    path_length_m: dict[str, float] = field(default_factory=dict)
    """Distance each robot drove [m]."""
    task_path_length_m: dict[int, float] = field(default_factory=lambda: defaultdict(float))
    """Distance driven while each task was the robot's current one [m]."""
    task_start_pose: dict[int, tuple[float, float, float]] = field(default_factory=dict)
    """Where the robot stood when each task first became its current one: (x [m], y [m], yaw [rad])."""
    state_time_s: dict[str, dict[str, float]] = field(default_factory=dict)
    """Sim seconds each robot spent in each leaf state [s]."""
    state_entries: dict[str, Counter[str]] = field(default_factory=dict)
    """How often each robot entered each leaf state (the initial WAIT_FOR_GOAL counts once)."""
    yields: Counter[str] = field(default_factory=Counter)
    """YIELD decisions per robot."""
    passes: Counter[str] = field(default_factory=Counter)
    """PASS decisions per robot."""
    task_longest_stand_s: dict[int, float] = field(default_factory=dict)
    """The longest each task's robot was under way to its station (driving, in PASS or in YIELD)
    without getting PROGRESS_STEP_M nearer to it, waits for other robots included [s]: a jam that
    dissolves late shows here, though every task arrives."""
    robot_robot_collisions: int = 0
    """Robot-robot contact episodes."""
    robot_wall_collisions: int = 0
    """Robot-wall contact episodes."""

    def __post_init__(self) -> None:
        self._stands: dict[int, tuple[float, float, float]] = {}  # task -> (nearest [m], since, last seen [s])
        for name in self.robot_names:
            self.path_length_m.setdefault(name, 0.0)
            self.state_time_s.setdefault(name, defaultdict(float))
            self.state_entries.setdefault(name, Counter({RobotState.WAIT_FOR_GOAL: 1}))

    def record_motion(self, moves: Iterable[tuple[str, int, float, str, int | None]], dt_s: float,
                      poses: np.ndarray) -> None:
        """One physics step: (robot, its row in `poses`, distance moved [m], its state, its current task
        id) per robot; `poses` the (N, 3) poses before the step."""
        for name, index, d, state, task_id in moves:
            self.path_length_m[name] += d
            self.state_time_s[name][state] += dt_s
            if task_id is not None:
                self.task_path_length_m[task_id] += d
                if task_id not in self.task_start_pose:
                    x, y, yaw = poses[index].tolist()
                    self.task_start_pose[task_id] = (x, y, yaw)

    def record_goal_distance(self, task_id: int, goal_m: float, now_s: float) -> None:
        """A robot under way for `task_id` is `goal_m` from its station at `now_s` (called every
        physics step while it is under way; a gap between two calls, at the station or paused, is
        not a stand)."""
        best_m, since_s, seen_s = self._stands.get(task_id, (math.inf, now_s, now_s))
        if now_s - seen_s > STAND_GAP_S or goal_m < best_m - PROGRESS_STEP_M:
            # after a gap, measured afresh from where it is: a task preempted near its station and
            # resumed 140 m round from it kept the best of its first stretch, and its 100 s drive
            # back, nearer all the way, counted as a stand (random floor 4, soak 20261241 #7)
            best_m, since_s = goal_m, now_s
        self._stands[task_id] = (best_m, since_s, now_s)
        stand_s = now_s - since_s
        if stand_s > self.task_longest_stand_s.get(task_id, 0.0):
            self.task_longest_stand_s[task_id] = stand_s

    def record_state_entry(self, robot: str, state: str) -> None:
        self.state_entries[robot][state] += 1

    def record_contact(self, with_robot: bool) -> None:
        if with_robot:
            self.robot_robot_collisions += 1
        else:
            self.robot_wall_collisions += 1

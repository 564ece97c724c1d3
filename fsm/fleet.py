"""The fleet: one `TaskManager` and one `RobotStateMachine` per robot, sharing a sim clock.

```python
fleet = Fleet(config)                       # or Fleet(config, TaskStore(path)) to persist
fleet.manager.assign("tiago_1", "pharmacy", 7, "delivery", wait_time=5.0)
fleet.tick(0.1)                             # sim time [s]; every machine in config order
fleet.robots["tiago_1"].state               # "NAVIGATE_TO_GOAL"
fleet.robots["tiago_1"].arrived()           # the simulator reached the station
```

The manager's clock is the fleet's sim time (`now_s`, the last `tick`), so task times and audit
rows are in sim seconds. On a restart from a store that already holds tasks, the manager restores
them (ongoing ones pending again, at the front of their priority) along with paused robots and
the emergency stop; each machine picks that up on the first `tick`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from fsm.command_checks import ReachCheck
from fsm.config.fleet_config import FleetConfig
from fsm.constants import DEFAULT_MAX_WAIT_S
from fsm.custody import DEFAULT_CUSTODY_TIMEOUT_S
from fsm.robot_fsm import RobotStateMachine
from fsm.roles import Roles
from fsm.state_change import StateChange
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore

__all__ = ["Fleet", "RobotStateChange"]


@dataclass(frozen=True)
class RobotStateChange:
    """A state change of one robot's machine, as collected by `Fleet.state_changes()`."""

    robot: str
    change: StateChange


class Fleet:
    """One task manager and the state machines of every robot in `config`, in config order.

    store: the task store (None: in memory); the manager owns it and `close()` closes it
    preempt: whether a more urgent pending task preempts a robot's ongoing one
    reach_check: refuses a task whose station the robot cannot fit to (`fsm.command_checks`)
    roles: who may do what (`fsm.roles`; None: everyone is a supervisor)
    max_wait_s: a task below priority 9 waiting this long to start goes ahead (0: strict order)
    custody_timeout_s: how long a robot waits at the station for a secure task's recipient [s]
    """

    def __init__(self, config: FleetConfig, store: TaskStore | None = None, *,
                 preempt: bool = True, reach_check: ReachCheck | None = None,
                 roles: Roles | None = None, max_wait_s: float = DEFAULT_MAX_WAIT_S,
                 custody_timeout_s: float = DEFAULT_CUSTODY_TIMEOUT_S) -> None:
        self._now_s = 0.0
        self.manager = TaskManager(config, store, clock=self._clock, preempt=preempt,
                                   reach_check=reach_check, roles=roles, max_wait_s=max_wait_s)
        self.robots: dict[str, RobotStateMachine] = {}
        self._changes: list[RobotStateChange] = []
        for name in config.robots:
            fsm = RobotStateMachine(name, self.manager, custody_timeout_s)
            fsm.add_listener(self._collector(name))
            self.robots[name] = fsm

    def _clock(self) -> float:
        return self._now_s

    def _collector(self, name: str) -> Callable[[StateChange], None]:
        def collect(change: StateChange) -> None:
            self._changes.append(RobotStateChange(name, change))
        return collect

    @property
    def now_s(self) -> float:
        """Fleet sim time: the last `tick(now_s)` [s] (0 before the first)."""
        return self._now_s

    def tick(self, now_s: float) -> None:
        """Set the clock to `now_s` [s], announce tasks that waited too long (promoted), and tick
        every robot's machine, in config order."""
        if now_s < self._now_s:
            raise ValueError(f"fleet time went backwards ({now_s} < {self._now_s})")
        self._now_s = now_s
        self.manager.promote_waiting()
        for fsm in self.robots.values():
            fsm.tick(now_s)

    def state_changes(self) -> list[RobotStateChange]:
        """Every robot state change since the last call, in the order they happened."""
        changes, self._changes = self._changes, []
        return changes

    def states(self) -> dict[str, str]:
        """Each robot's current leaf state, in config order."""
        return {name: fsm.state for name, fsm in self.robots.items()}

    def close(self) -> None:
        """Close the manager (and its store)."""
        self.manager.close()

    def __enter__(self) -> Fleet:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

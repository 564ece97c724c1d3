"""`CustodyDesk`: the task manager's chain-of-custody side (see `fsm.custody`). It decides whether
a new task is secure and hashes its PIN, and plans each custody step into the `TaskChange` of the
command or robot notification that causes it, so a step and its custody record commit together.

It holds, in memory, each awaiting task's wrong-PIN count and the recipient who authenticated:
after a restart a restored secure task is driven to its station again and awaits a new PIN entry
(its origin, and a return under way, are kept in the task itself).

Origin rule: a secure task is loaded where its robot is when it starts, as `locate(robot)` says
(the engine gives the station nearest the robot's position, by straight-line distance; a robot
standing at a station loads there). Without a locator (a bare fleet), the station of the robot's
latest task that reached its station, else the robot's start station.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping

from fsm.config.errors import TaskRejected
from fsm.config.fleet_config import FleetConfig
from fsm.custody import MAX_PIN_TRIES, CustodyAction, PinResult, check_pin, hash_pin, is_returning, verify_pin
from fsm.task import Task, TaskStatus
from fsm.task_change import TaskChange, copy_fields
from fsm.task_plans import TaskPlanner

__all__ = ["CustodyDesk", "StationLocator"]

StationLocator = Callable[[str], str | None]
"""robot name -> the station it is at (or nearest to), None when not known."""


class CustodyDesk:
    """Plans custody steps against the manager's `tasks` through its `planner`."""

    def __init__(self, config: FleetConfig, tasks: Mapping[int, Task], planner: TaskPlanner) -> None:
        self._config = config
        self._tasks = tasks
        self._planner = planner
        self.locate: StationLocator | None = None
        self._wrong: dict[int, int] = {}  # task id -> wrong PINs entered
        self._recipient: dict[int, str] = {}  # task id -> who authenticated

    # ---- a new task ---------------------------------------------------------------------------
    def secure_fields(self, task_type: str, secure: bool | None, pin: str | None) -> tuple[bool, str | None]:
        """(secure, pin_hash) of a new task: `secure` None takes its task type's; a secure task
        needs a PIN, a plain one takes none (`TaskRejected`, field pin or secure)."""
        if secure is not None and not isinstance(secure, bool):
            raise TaskRejected(f"must be true or false, got {secure!r}", field="secure")
        is_secure = task_type in self._config.secure_task_types if secure is None else secure
        if not is_secure:
            if pin is not None:
                raise TaskRejected("only a secure task takes a recipient PIN", field="pin")
            return False, None
        if pin is None:
            why = f"task type {task_type!r} is secure" if secure is None else "a secure task"
            raise TaskRejected(f"{why}: the sender must set a recipient PIN (4 to 8 digits)", field="pin")
        return True, hash_pin(check_pin(pin))

    def check_schedulable(self, task_type: str) -> str:
        """`task_type`, unless it is secure: a schedule's runs have no sender to set their PIN."""
        if task_type in self._config.secure_task_types:
            raise TaskRejected(f"task type {task_type!r} is secure and cannot be scheduled: each run would need "
                               "its sender's recipient PIN", field="task_type")
        return task_type

    # ---- robot notifications ------------------------------------------------------------------
    def origin_for(self, task: Task) -> str | None:
        """Where a secure task that starts now is loaded (None: not secure, or already loaded)."""
        if not task.secure or task.origin is not None:
            return None
        robot = task.robot_name
        if self.locate is not None:
            return self.locate(robot)
        arrived = [t for t in self._tasks.values()
                   if t.robot_name == robot and t.arrived_at is not None and t.id != task.id]
        if arrived:
            return max(arrived, key=lambda t: (t.arrived_at or 0.0, t.id)).goal_id
        start = self._config.robots[robot].start if robot in self._config.robots else None
        return start if isinstance(start, str) else None

    def loaded(self, change: TaskChange, task: Task) -> None:
        """Record `loaded` if `change` just set the started secure task's origin."""
        version = change.updates[task.id][0]
        if version.secure and version.origin is not None and task.origin is None:
            self._forget(task.id)
            change.custody(CustodyAction.LOADED, version, version.origin, version.robot_name)

    def arrived(self, change: TaskChange, task: Task) -> None:
        """The robot with a secure task reached its station: it awaits the recipient."""
        if task.secure:
            change.custody(CustodyAction.AWAITING_RECIPIENT, change.updates[task.id][0], task.goal_id,
                           task.robot_name)

    def awaiting(self, task: Task | None) -> bool:
        """An ongoing secure task at its station, not yet authenticated nor going back."""
        return (task is not None and task.secure and task.status is TaskStatus.ONGOING
                and task.arrived_at is not None and not is_returning(task) and task.id not in self._recipient)

    def delivered(self, change: TaskChange, task: Task) -> None:
        """Before a secure task completes: the recipient has it (refused if nobody authenticated)."""
        if not task.secure:
            return
        who = self._recipient.get(task.id)
        if who is None:
            raise ValueError(f"task {task.id} is secure and nobody entered its PIN")
        version = dataclasses.replace(task, status=TaskStatus.COMPLETED, finished_at=change.time_s)
        change.custody(CustodyAction.DELIVERED, version, task.goal_id, who)
        change.apply.append(lambda: self._forget(task.id))

    def returned(self, change: TaskChange, task: Task) -> None:
        """The returning task's robot is back at the origin: the task is returned, drawer locked."""
        if not is_returning(task):
            raise ValueError(f"task {task.id} is not going back to where it was loaded")
        version = dataclasses.replace(task, status=TaskStatus.RETURNED, finished_at=change.time_s)
        change.custody(CustodyAction.RETURNED, version, task.origin, task.robot_name, "drawer locked")
        self._planner.notified(change, task, version, "returned", task.reason)
        change.apply.append(lambda: self._forget(task.id))

    # ---- the recipient and the operator -------------------------------------------------------
    def enter_pin(self, change: TaskChange, task: Task, pin: str, who: str) -> PinResult:
        """Check `pin` for the awaiting `task`: authenticated, or pin_rejected (and the item goes
        back after MAX_PIN_TRIES wrong ones)."""
        if verify_pin(pin, task.pin_hash):
            change.custody(CustodyAction.AUTHENTICATED, task, task.goal_id, who)
            change.apply.append(lambda: self._recipient.__setitem__(task.id, who))
            return PinResult(task.robot_name, task.id, True, MAX_PIN_TRIES - self._wrong.get(task.id, 0), False)
        wrong = self._wrong.get(task.id, 0) + 1
        left = MAX_PIN_TRIES - wrong
        change.custody(CustodyAction.PIN_REJECTED, task, task.goal_id, who,
                       f"wrong PIN, {left} of {MAX_PIN_TRIES} tries left")
        change.apply.append(lambda: self._wrong.__setitem__(task.id, wrong))
        if left <= 0:
            self.send_back(change, task, f"{MAX_PIN_TRIES} wrong PINs")
        return PinResult(task.robot_name, task.id, False, max(0, left), left <= 0)

    def send_back(self, change: TaskChange, task: Task, why: str, seq: int | None = None) -> None:
        """The loaded `task` goes back to its origin (event "returning"; `reason` says why);
        `seq`: its queue position if it is pending (restored after a restart)."""
        if task.origin is None:
            raise TaskRejected(f"task {task.id} has not been loaded", field="task_id")
        if is_returning(task):
            raise TaskRejected(f"task {task.id} is already going back to {task.origin}", field="task_id")
        reason = f"returning to {task.origin}: {why}"
        version = dataclasses.replace(task, reason=reason)
        change.updates[task.id] = (version, seq)
        change.event("returning", task.robot_name, version, reason)
        change.apply.append(lambda: copy_fields(version, task))

    def _forget(self, task_id: int) -> None:
        self._wrong.pop(task_id, None)
        self._recipient.pop(task_id, None)

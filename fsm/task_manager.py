"""The task manager (paper Sect. 3): owns every task and each robot's queue, validates operator
commands, takes robot notifications, persists and audits every change, and tells observers.

Flow of one command: validate (a bad argument raises `TaskRejected` naming the field, and nothing
changes) -> write the change and its audit rows to the `TaskStore` in one transaction -> apply it
in memory -> deliver `FleetEvent`s to observers -> return. Events are delivered in commit order:
if an observer calls back into the manager (a robot state machine starting its next task on
"assigned"), the new change is committed at once but its events are queued behind the ones still
being delivered, so every observer sees the same order.

Preemption (`preempt=True`): whenever a robot's most urgent pending task has a strictly higher
priority than its ongoing one, the ongoing task goes back to pending at the front of its priority
and a "preempted" event follows the event that caused it ("assigned" or "reprioritised"). The
robot's state machine reacts to "preempted" by dropping its navigation and asking `next_task`.

The pieces: argument checks in `fsm.command_checks`, planning each change in `fsm.task_plans`
(a `fsm.task_change.TaskChange`), delivery to observers in `fsm.event_outbox`, restart in
`fsm.task_restore`.

Robot notifications with a wrong status are programming errors and raise `ValueError`.
"""

from __future__ import annotations

import contextlib
import getpass
import logging
import math
import threading
import time
from collections.abc import Callable, Iterator

from fsm.command_checks import (
    ReachCheck,
    check_in_service,
    check_notified,
    check_priority,
    check_reachable,
    check_robot,
    check_station,
    check_task_id,
    check_task_type,
    check_wait_time,
)
from fsm.config.errors import TaskRejected
from fsm.config.fleet_config import FleetConfig
from fsm.constants import DEFAULT_MAX_WAIT_S, PRIORITY_MAX
from fsm.custody import PinResult, check_pin
from fsm.custody_desk import CustodyDesk, StationLocator
from fsm.deadlines import check_deadline
from fsm.dispatch import DispatchChoice, TravelTime, choose_robot
from fsm.event_outbox import EventOutbox, Observer
from fsm.fleet_events import FleetEvent, FleetEventKind
from fsm.queue_promotion import execution_order, is_promoted, next_promotion_s, promotion_note
from fsm.roles import REFUSED, ROLES_CHANGED, Action, NotPermitted, Role, Roles, may
from fsm.schedule_book import ScheduleBook
from fsm.schedules import Schedule, every_problem, from_problem, until_problem
from fsm.task import Task, TaskStatus
from fsm.task_change import TaskChange
from fsm.task_plans import TaskPlanner
from fsm.task_queue import RobotQueue
from fsm.task_restore import STATE_ESTOP, STATE_OUT, STATE_PAUSED, load_holds, plan_restore
from fsm.task_store import AuditRow, TaskStore

__all__ = ["TaskManager", "Observer"]

logger = logging.getLogger(__name__)

HELD_AFTER_RELEASE = "held after the emergency stop was released: resume it to go on"
"""Why every robot is paused when the emergency stop is released (ISO 3691-4: nothing restarts by itself)."""


def _default_operator() -> str:
    try:
        return getpass.getuser()
    except Exception:  # no USER/LOGNAME and no passwd entry (containers, some Windows setups)
        return "unknown"


class TaskManager:
    """Validates and applies commands, owns all tasks and queues, tells observers.

    `store`: where tasks live (None: a fresh in-memory store); the manager owns it and closes it
    in `close()`. Constructing a manager on a store that already holds tasks restores them: final
    tasks stay final, ongoing ones become pending at the front of their priority ("restored"),
    queues come back in their exact order; an unfinished task whose station is not in the
    configuration (the map changed) is kept and failed with that reason ("failed"). `clock`
    gives fleet time [s] (sim seconds in a simulation). `operator` is written into the audit
    (default: the OS user name), with the role `roles` gives that user (`fsm.roles`; None: no
    roles file, everyone is a supervisor). A supervisor-only command from an operator raises
    `NotPermitted` (one line saying who may) and is audited as `refused`; nothing changes.
    `reach_check` (the simulator's geometry) refuses a task whose station the robot cannot fit
    to, at assignment and at reassignment.
    `max_wait_s`: a task below priority 9 that has waited this long to start runs ahead of every
    task below 9 (`fsm.queue_promotion`; 0: the paper's strict order); `promote_waiting()`
    announces each such task once ("promoted").
    """

    def __init__(self, config: FleetConfig, store: TaskStore | None = None,
                 clock: Callable[[], float] = time.time, operator: str | None = None,
                 preempt: bool = True, reach_check: ReachCheck | None = None,
                 roles: Roles | None = None, max_wait_s: float = DEFAULT_MAX_WAIT_S) -> None:
        if not (isinstance(max_wait_s, int | float) and math.isfinite(max_wait_s) and max_wait_s >= 0):
            raise ValueError(f"max_wait_s must be a number of seconds >= 0 (0: off), got {max_wait_s!r}")
        self.max_wait_s = float(max_wait_s)
        self._promoted: set[int] = set()  # tasks whose promotion was announced
        self._promotion_due_s = -math.inf if self.max_wait_s > 0.0 else math.inf  # promote_waiting() looks from then
        self._config = config
        self._reach_check = reach_check
        self._roles = roles if roles is not None else Roles()
        self._acting_role: Role | None = None  # set inside `acting_as`
        self._store = store if store is not None else TaskStore()
        self._clock = clock
        self.operator = operator if operator is not None else _default_operator()
        self.preempt = preempt
        self._lock = threading.RLock()
        self._tasks: dict[int, Task] = {}
        self._queues: dict[str, RobotQueue] = {name: RobotQueue(name) for name in config.robots}
        self._ongoing: dict[str, Task | None] = {name: None for name in config.robots}
        self._planner = TaskPlanner(self._tasks, self._queues, self._ongoing)
        self._custody = CustodyDesk(config, self._tasks, self._planner)
        self._paused: set[str] = set()
        self._out_of_service: set[str] = set()
        self._estop = False
        self._outbox = EventOutbox(self._lock)
        self._next_id = self._store.next_task_id()
        self._restored: tuple[FleetEvent, ...] = ()
        self._restore()
        self._schedules = ScheduleBook.from_store(self._store)

    # ------------------------------------------------------------------------------ restart
    def _restore(self) -> None:
        stored = self._store.load_tasks()
        change = TaskChange(self._clock(), None)
        self._next_id = plan_restore(stored, self._config.stations, self._queues, self._tasks,
                                     change, self._planner.requeue_front, self._next_id)
        self._paused, self._estop, self._out_of_service = load_holds(self._store, self._queues)
        if self._estop:
            logger.warning("the fleet was emergency-stopped when the manager stopped; still stopped")
        if change.updates:
            self._write(change)
            self._restored = tuple(change.events)
        # announced before the restart: stays promoted even if the clock started again (a new sim run)
        self._promoted = self._store.task_ids_with_action(FleetEventKind.PROMOTED) & {
            t.id for q in self._queues.values() for t in q.ordered()}

    @property
    def restored_events(self) -> tuple[FleetEvent, ...]:
        """The "restored" events of startup (they happened before anyone could subscribe)."""
        return self._restored

    # ------------------------------------------------------------------------------ plumbing
    def _write(self, change: TaskChange) -> None:
        """Commit `change` to the store, then apply it in memory (a store failure changes nothing)."""
        self._store.write(insert=list(change.inserts.values()),
                          update=list(change.updates.values()),
                          audit=change.audit(), state=change.state,
                          schedules=list(change.schedules.items()))
        for step in change.apply:
            step()

    def _commit(self, change: TaskChange) -> None:
        self._write(change)
        # a queue may have changed: look again at the next promote_waiting() (never when promotion is off)
        self._promotion_due_s = -math.inf if self.max_wait_s > 0.0 else math.inf
        self._outbox.emit(change.events)

    def _command_change(self) -> TaskChange:
        """A change made by the acting user, audited with their role."""
        return TaskChange(self._clock(), self.operator, self.role.value)

    def subscribe(self, callback: Observer) -> Callable[[], None]:
        """Call `callback(event)` after every committed change; returns an unsubscribe function."""
        return self._outbox.subscribe(callback)

    # ------------------------------------------------------------------------------ roles
    @property
    def role(self) -> Role:
        """The acting user's role (`operator` in `roles`, or the one `acting_as` gives)."""
        return self._acting_role if self._acting_role is not None else self._roles.role_of(self.operator)

    @contextlib.contextmanager
    def acting_as(self, actor: str, role: Role) -> Iterator[None]:
        """Run the commands inside as `actor` with `role` (audited so), not as the console's user:
        for tasks a timetable makes (a scenario's `tasks`, a recurring schedule)."""
        with self._lock:
            saved = self.operator, self._acting_role
            self.operator, self._acting_role = actor, role
            try:
                yield
            finally:
                self.operator, self._acting_role = saved

    @property
    def roles(self) -> Roles:
        return self._roles

    def _require(self, action: Action, *, task_id: int | None = None, robot: str | None = None) -> None:
        """Refuse `action` unless the acting user's role may do it: audited (`refused`, with the
        role), logged, and raised as `NotPermitted` with one line saying who may."""
        role = self.role
        if may(role, action):
            return
        message = self._roles.refusal(action, self.operator)
        self._store.record(REFUSED, self._clock(), task_id=task_id, robot=robot, operator=self.operator,
                           detail=message, role=role.value)
        logger.warning("refused: %s", message)
        raise NotPermitted(message)

    def change_roles(self, roles: Roles) -> Roles:
        """Replace the roles (supervisor only): saved to the roles file (`roles.path`, else the
        current one's), audited `roles_changed`; returns the roles now in force."""
        with self._lock:
            self._require(Action.CHANGE_ROLES)
            if roles.path is None:
                roles = Roles(roles.supervisors, roles.operators, roles.configured, self._roles.path)
            if roles.path is not None:
                roles.save()
            self._store.record(ROLES_CHANGED, self._clock(), operator=self.operator,
                               detail=roles.summary(), role=self.role.value)
            self._roles = roles
            logger.info("roles changed by %s: %s", self.operator, roles.summary())
            return roles

    # ------------------------------------------------------------------------------ validation
    # ------------------------------------------------------------------------------ commands
    def assign(self, robot: str | None, station: str, priority: int, task_type: str,
               wait_time: float | None = None, *, travel_s: TravelTime | None = None,
               schedule: Schedule | None = None, deadline_s: float | None = None,
               secure: bool | None = None, pin: str | None = None, note: str | None = None) -> Task:
        """Create a pending task for `robot` to go to `station` (paper Sect. 3); returns a copy.

        `robot=None` is "any robot": the in-service robot that would finish it soonest
        (`fsm.dispatch`, with trips from `travel_s`); the "assigned" event's detail says why.
        `schedule`: the schedule whose due run this task is (`run_due_schedules`): the task is
        tagged with it, and its next run is stored in the same transaction.
        `deadline_s`: the fleet time [s] it is due by (must be later than now), None: none.


        `secure` (None: as its task type says) hands the item over only for the recipient `pin`
        (4-8 digits, set by the sender; only its salted hash is kept): see `fsm.custody`.
        `note`: why the task goes where it goes, put before the dispatch's reason in the
        "assigned" event's detail."""
        with self._lock:
            station = check_station(self._config, station)
            priority = check_priority(priority)
            task_type = check_task_type(self._config, task_type)
            wait = check_wait_time(wait_time)
            deadline = check_deadline(deadline_s, self._clock())
            if priority == PRIORITY_MAX and schedule is None:
                self._require(Action.SET_PRIORITY_9, robot=robot)
            is_secure, pin_hash = self._custody.secure_fields(task_type, secure, pin)
            detail = None
            if robot is None:
                choice = self.choose_robot(station, priority, wait, travel_s)
                robot, detail = choice.robot, choice.explanation()
                logger.info("task for %s: %s", station, detail)
            robot = check_in_service(self._out_of_service, check_robot(self._config, robot))
            detail = "; ".join(d for d in (note, detail) if d) or None
            check_reachable(self._reach_check, robot, station)
            change = (self._command_change() if schedule is None  # a schedule's run: allowed when it was added
                      else TaskChange(self._clock(), f"schedule {schedule.id}"))
            task = Task(id=self._next_id, goal_id=station, task_type=task_type, robot_name=robot,
                        priority=priority, wait_time=wait, assigned_at=change.time_s, deadline_s=deadline,
                        schedule_id=schedule.id if schedule is not None else None,
                        secure=is_secure, pin_hash=pin_hash)
            if schedule is not None:
                self._schedules.plan_run(change, schedule)
                detail = "; ".join(d for d in (schedule.run_detail(), detail) if d)
            self._planner.assign(change, task, detail, self.preempt)
            change.apply.append(lambda: setattr(self, "_next_id", task.id + 1))
            self._commit(change)
            return task.copy()

    def choose_robot(self, station: str, priority: int, wait_time: float | None,
                     travel_s: TravelTime | None, exclude: frozenset[str] = frozenset()) -> DispatchChoice:
        """The in-service, unpaused robot (not in `exclude`) that would finish a new task soonest;
        `TaskRejected` (field robot) when none can."""
        with self._lock:
            if travel_s is None:
                raise TaskRejected("'any robot' needs travel-time estimates, and none were given",
                                   field="robot")
            candidates = {name: (self._ongoing[name], self._queues[name].ordered())
                          for name in self._config.robots
                          if name not in self._out_of_service and name not in self._paused
                          and name not in exclude}
            choice = choose_robot(candidates, station, priority, wait_time, travel_s) if candidates else None
            if choice is None:
                why = "can reach it" if candidates else "is in service and not paused"
                raise TaskRejected(f"no robot {why} (station {station!r})", field="robot")
            return choice

    def reassign(self, task_id: int, robot: str, detail: str | None = None) -> Task:
        """Give a pending task to another robot (to the back of its priority there); returns a copy."""
        with self._lock:
            task = check_task_id(self._tasks, task_id)
            robot = check_in_service(self._out_of_service, check_robot(self._config, robot))
            if task.status is not TaskStatus.PENDING:
                raise TaskRejected(f"task {task.id} is {task.status.value}; only a pending task can move "
                                   "to another robot", field="task_id")
            if robot == task.robot_name:
                raise TaskRejected(f"task {task.id} is already {robot}'s", field="robot")
            check_reachable(self._reach_check, robot, task.goal_id)
            if task.secure and task.origin is not None:
                raise TaskRejected(f"task {task.id}'s item is locked in {task.robot_name}'s drawer; "
                                   "it cannot move to another robot", field="task_id")
            change = self._command_change()
            self._planner.reassign(change, task, robot, detail, self.preempt)
            self._commit(change)
            return task.copy()

    def set_out_of_service(self, robot: str, out: bool, travel_s: TravelTime | None = None) -> list[Task]:
        """Take a robot out of service (it gets no new task and starts none; its ongoing task
        goes on) or back. Going out, each of its pending tasks is offered to the other robots
        through `fsm.dispatch` and moves to the one that would finish it soonest; a task no
        other robot can take stays queued. Returns copies of the tasks moved. Taking a robot out
        is for supervisors only; putting it back is not."""
        with self._lock:
            robot = check_robot(self._config, robot)
            if out == (robot in self._out_of_service):
                return []
            if out:
                self._require(Action.TAKE_OUT_OF_SERVICE, robot=robot)
            change = self._command_change()
            after = (self._out_of_service | {robot}) if out else (self._out_of_service - {robot})
            change.state = {STATE_OUT: sorted(after)}
            change.event("out_of_service" if out else "back_in_service", robot, None)
            change.apply.append(lambda: setattr(self, "_out_of_service", after))
            self._commit(change)
            moved = []
            for task in (self._queues[robot].ordered() if out and travel_s is not None else []):
                try:
                    choice = self.choose_robot(task.goal_id, task.priority, task.wait_time, travel_s,
                                               exclude=frozenset({robot}))
                except TaskRejected as exc:
                    logger.warning("task %d stays with %s (out of service): %s", task.id, robot, exc)
                    continue
                detail = f"{robot} out of service; {choice.explanation()}"
                moved.append(self.reassign(task.id, choice.robot, detail))
            return moved

    def acknowledge(self, what: str, *, robot: str | None = None, task_id: int | None = None) -> str:
        """Record in the audit that the operator acknowledged an alert (`what`: its reason);
        returns the operator's name as recorded."""
        with self._lock:
            if not isinstance(what, str) or not what.strip():
                raise TaskRejected(f"must be a non-empty text, got {what!r}", field="alert")
            self._store.record("acknowledged", self._clock(), task_id=task_id, robot=robot,
                               operator=self.operator, detail=what, role=self.role.value)
            return self.operator

    def cancel(self, task_id: int, reason: str = "cancelled by operator") -> Task:
        """Cancel a pending or ongoing task; returns a copy. A secure task: supervisors only; once
        loaded it is not dropped: its item goes back to where it was loaded ("returning"; `fsm.custody`)."""
        with self._lock:
            task = check_task_id(self._tasks, task_id)
            if not isinstance(reason, str) or not reason.strip():
                raise TaskRejected(f"must be a non-empty text, got {reason!r}", field="reason")
            if task.status.is_final:
                raise TaskRejected(f"task {task.id} is already {task.status.value}",
                                   field="task_id")
            if task.secure:
                self._require(Action.CANCEL_SECURE_TASK, task_id=task.id, robot=task.robot_name)
            change = self._command_change()
            if task.secure and task.origin is not None:
                self._custody.send_back(change, task, reason, self._queue_seq(task))
            else:
                self._planner.cancel(change, task, reason)
            self._commit(change)
            return task.copy()

    def _queue_seq(self, task: Task) -> int | None:
        queue = self._queues.get(task.robot_name)
        return queue.sequence_of(task.id) if queue is not None and task.id in queue else None

    # ------------------------------------------------------------------------------ custody
    def enter_pin(self, robot: str, pin: str, who: str | None = None) -> PinResult:
        """A recipient (`who`; default: the operator) enters `pin` on `robot`'s touch screen.
        The robot must be awaiting a recipient for its secure task at the station: the right PIN
        authenticates (the task completes after its wait_time), a wrong one is rejected, and the
        last wrong one (`fsm.custody.MAX_PIN_TRIES`) sends the item back. A PIN that is not 4-8
        digits is refused (`TaskRejected`) and not counted."""
        with self._lock:
            robot = check_robot(self._config, robot)
            task = self._ongoing[robot]
            if task is None or not self._custody.awaiting(task):
                raise TaskRejected(f"{robot} is not awaiting a recipient", field="robot")
            pin = check_pin(pin)
            who = self.operator if who is None else who
            if not isinstance(who, str) or not who.strip():
                raise TaskRejected(f"must be a non-empty name, got {who!r}", field="who")
            change = TaskChange(self._clock(), who)
            result = self._custody.enter_pin(change, task, pin, who)
            self._commit(change)
            return result

    def awaiting_recipient(self, robot: str) -> bool:
        """Whether `robot` stands at the station of its secure task, waiting for the PIN."""
        with self._lock:
            return self._custody.awaiting(self._ongoing[check_robot(self._config, robot)])

    def set_station_locator(self, locate: StationLocator | None) -> None:
        """Where a robot is, as a station id: a secure task is loaded there when it starts."""
        self._custody.locate = locate

    def reprioritise(self, task_id: int, priority: int) -> Task:
        """Change the priority of a pending task (it moves to the back of its new priority) or of
        an ongoing one; with preemption on, the robot's queue may then preempt its ongoing task."""
        with self._lock:
            task = check_task_id(self._tasks, task_id)
            priority = check_priority(priority)
            if task.status.is_final:
                raise TaskRejected(f"task {task.id} is already {task.status.value}",
                                   field="task_id")
            if priority == task.priority:
                raise TaskRejected(f"task {task.id} already has priority {priority}",
                                   field="priority")
            if priority == PRIORITY_MAX:
                self._require(Action.SET_PRIORITY_9, task_id=task.id, robot=task.robot_name)
            change = self._command_change()
            self._planner.reprioritise(change, task, priority, self.preempt)
            self._commit(change)
            return task.copy()

    def pause_robot(self, name: str) -> None:
        """Hold a robot: `next_task(name)` gives None until resumed. No-op if already paused."""
        with self._lock:
            name = check_robot(self._config, name)
            if name in self._paused:
                return
            self._set_paused(name, True)

    def resume_robot(self, name: str) -> None:
        """Let a paused robot run tasks again. No-op if not paused."""
        with self._lock:
            name = check_robot(self._config, name)
            if name not in self._paused:
                return
            self._set_paused(name, False)

    def _set_paused(self, name: str, paused: bool) -> None:
        change = self._command_change()
        after = (self._paused | {name}) if paused else (self._paused - {name})
        change.state = {STATE_PAUSED: sorted(after)}
        change.event("robot_paused" if paused else "robot_resumed", name, None)
        change.apply.append(lambda: setattr(self, "_paused", after))
        self._commit(change)

    def emergency_stop(self) -> None:
        """Stop the whole fleet: `next_task` gives None for every robot until released."""
        with self._lock:
            if self._estop:
                return
            change = self._command_change()
            change.state = {STATE_ESTOP: True}
            change.event("emergency_stop", None, None)
            change.apply.append(lambda: setattr(self, "_estop", True))
            self._commit(change)

    def release_emergency_stop(self, reason: str) -> None:
        """Release the emergency stop (supervisors only), saying why (`reason`: logged, and the
        detail of the "emergency_released" event and audit row). No-op if not stopped.

        Nothing restarts by itself (ISO 3691-4): every robot not already paused is paused in
        the same change ("robot_paused", detail `HELD_AFTER_RELEASE`, before "emergency_released"),
        so each stays where it stopped until `resume_robot`."""
        with self._lock:
            if not self._estop:
                return
            self._require(Action.RELEASE_EMERGENCY_STOP)
            if not isinstance(reason, str) or not reason.strip():
                raise TaskRejected(f"releasing the emergency stop needs a reason, got {reason!r}",
                                   field="reason")
            change = self._command_change()
            held = [name for name in self._config.robots if name not in self._paused]
            paused = self._paused | set(held)
            change.state = {STATE_ESTOP: False, STATE_PAUSED: sorted(paused)}
            for name in held:
                change.event("robot_paused", name, None, HELD_AFTER_RELEASE)
            change.event("emergency_released", None, None, reason.strip())
            change.apply.append(lambda: setattr(self, "_paused", paused))
            change.apply.append(lambda: setattr(self, "_estop", False))
            self._commit(change)
            logger.warning("emergency stop released by %s (%s): %s; %d robot(s) held until resumed",
                           self.operator, self.role.value, reason.strip(), len(held))

    # ------------------------------------------------------------------------------ schedules
    def add_schedule(self, robot: str | None, station: str, priority: int, task_type: str,
                     wait_time: float | None = None, *, every_s: float, from_s: float | None = None,
                     until_s: float | None = None) -> Schedule:
        """A recurring run (`fsm.schedules`): every `every_s` from `from_s` (None: now) until
        `until_s` (None: for ever), a task like `assign(robot, station, ...)` (`robot=None`: any
        robot, chosen at each run). Its first run is the first at or after now. Returns it."""
        with self._lock:
            station = check_station(self._config, station)
            priority = check_priority(priority)
            task_type = self._custody.check_schedulable(check_task_type(self._config, task_type))
            wait = check_wait_time(wait_time)
            if robot is not None:
                robot = check_robot(self._config, robot)
            now = self._clock()
            start = now if from_s is None else from_s
            for name, problem in (("every_s", every_problem(every_s)), ("from_s", from_problem(start)),
                                  ("until_s", None if from_problem(start) else until_problem(until_s, start))):
                if problem:
                    raise TaskRejected(problem, field=name)
            if priority == PRIORITY_MAX:  # its runs are priority 9 too: decided here, once
                self._require(Action.SET_PRIORITY_9, robot=robot)
            change = TaskChange(now, self.operator, self.role.value)
            draft = Schedule(id=0, every_s=float(every_s), from_s=float(start),
                             until_s=None if until_s is None else float(until_s), robot=robot,
                             goal_id=station, priority=priority, task_type=task_type, wait_time=wait)
            schedule = self._schedules.plan_add(change, draft)
            self._commit(change)
            return schedule

    def pause_schedule(self, schedule_id: int) -> Schedule:
        """Stop a schedule making tasks (its tasks already made stay); no-op if paused."""
        return self._set_schedule_paused(schedule_id, True)

    def resume_schedule(self, schedule_id: int) -> Schedule:
        """Let a paused schedule run again, from its first run at or after now; no-op if running."""
        return self._set_schedule_paused(schedule_id, False)

    def _set_schedule_paused(self, schedule_id: int, paused: bool) -> Schedule:
        with self._lock:
            schedule = self._schedules.get(schedule_id)
            if schedule.paused == paused:
                return schedule
            change = self._command_change()
            version = self._schedules.plan_pause(change, schedule, paused)
            self._commit(change)
            return version

    def delete_schedule(self, schedule_id: int) -> Schedule:
        """Remove a schedule (the tasks it made stay as they are); returns it as it was."""
        with self._lock:
            schedule = self._schedules.get(schedule_id)
            change = self._command_change()
            self._schedules.plan_delete(change, schedule)
            self._commit(change)
            return schedule

    def run_due_schedules(self, travel_s: TravelTime | None = None, now_s: float | None = None) -> list[Task]:
        """Make every schedule run due at `now_s` (None: the clock), earliest first, each an
        ordinary task (`assign`) tagged with its schedule, committed together with the schedule's
        next run. A run that cannot be assigned (its robot out of service, no robot can reach the
        station) is skipped and audited ("schedule_skipped"). Returns copies of the new tasks."""
        with self._lock:
            now = self._clock() if now_s is None else now_s
            made = []
            while (schedule := self._schedules.next_due(now)) is not None:
                try:
                    made.append(self.assign(schedule.robot, schedule.goal_id, schedule.priority,
                                            schedule.task_type, schedule.wait_time, travel_s=travel_s,
                                            schedule=schedule))
                except TaskRejected as exc:
                    logger.warning("%s: run due at %g s skipped: %s", schedule.label(), schedule.next_at_s, exc)
                    change = TaskChange(self._clock(), f"schedule {schedule.id}")
                    self._schedules.plan_run(change, schedule, skipped=str(exc))
                    self._commit(change)
            return made

    def schedules(self) -> list[Schedule]:
        """Every schedule (immutable values), in id order."""
        with self._lock:
            return self._schedules.all()

    def schedule(self, schedule_id: int) -> Schedule:
        """One schedule; an unknown id is `TaskRejected` (field schedule_id)."""
        with self._lock:
            return self._schedules.get(schedule_id)

    @property
    def schedules_active(self) -> bool:
        """Some schedule is unpaused and has a run still to come."""
        with self._lock:
            return self._schedules.any_active

    # ------------------------------------------------------------------------------ robot side
    def next_task(self, robot: str) -> Task | None:
        """The task `robot` should run now (a copy, still pending), or None: queue empty, robot
        paused or out of service, or the fleet emergency-stopped."""
        with self._lock:
            if robot not in self._queues:
                raise ValueError(f"unknown robot {robot!r}")
            if self._estop or robot in self._paused or robot in self._out_of_service:
                return None
            order = self._order(robot)
            return order[0].copy() if order else None

    def _order(self, robot: str) -> list[Task]:
        """The robot's queued tasks in the order it runs them (waiting ones promoted)."""
        return execution_order(self._queues[robot].ordered(), self._clock(), self.max_wait_s, self._promoted)

    def promote_waiting(self) -> list[Task]:
        """Announce every queued task that has now waited `max_wait_s` to start: a "promoted" event
        and audit row each (once per task), and a log line. Returns copies of those tasks. Cheap
        to call often (every physics step): it looks at the queues only when a promotion may be due."""
        if self._clock() < self._promotion_due_s:  # the common case, without the lock (a float read)
            return []
        with self._lock:
            now = self._clock()
            if self.max_wait_s <= 0.0 or now < self._promotion_due_s:
                return []
            note = promotion_note(self.max_wait_s)
            change = TaskChange(now, None)
            newly: list[Task] = []
            waiting: list[Task] = []
            for queue in self._queues.values():
                for task in queue.ordered():
                    if task.id in self._promoted:
                        continue
                    (newly if is_promoted(task, now, self.max_wait_s) else waiting).append(task)
            for task in newly:
                logger.info("task %d (priority %d) of %s promoted: %s", task.id, task.priority,
                            task.robot_name, note)
                change.event(FleetEventKind.PROMOTED, task.robot_name, task, note)
            if newly:
                change.apply.append(lambda: self._promoted.update(t.id for t in newly))
                self._commit(change)
            self._promotion_due_s = next_promotion_s(waiting, self.max_wait_s)
            return [t.copy() for t in newly]

    def is_promoted(self, task_id: int) -> bool:
        """Whether a queued task now runs ahead of its priority because it waited `max_wait_s`."""
        with self._lock:
            task = check_task_id(self._tasks, task_id)
            return task.status is TaskStatus.PENDING and (task.id in self._promoted
                                                          or is_promoted(task, self._clock(), self.max_wait_s))

    def notify_started(self, task_id: int) -> Task:
        """The robot began `task_id`: pending -> ongoing, started_at set, out of the queue."""
        with self._lock:
            task = check_notified(self._tasks, task_id, TaskStatus.PENDING)
            robot = task.robot_name
            queue = self._queues.get(robot)
            if queue is None:
                raise ValueError(f"task {task.id} is for {robot!r}, which is not in the fleet")
            current = self._ongoing[robot]
            if current is not None:
                raise ValueError(f"robot {robot} is already running task {current.id}")
            change = TaskChange(self._clock(), None)
            self._planner.started(change, task, queue, self._custody.origin_for(task))
            self._custody.loaded(change, task)
            self._commit(change)
            return task.copy()

    def notify_arrived(self, task_id: int) -> Task:
        """The robot reached the task's station (it may now wait `wait_time`)."""
        with self._lock:
            task = check_notified(self._tasks, task_id, TaskStatus.ONGOING)
            change = TaskChange(self._clock(), None)
            self._planner.arrived(change, task)
            self._custody.arrived(change, task)
            self._commit(change)
            return task.copy()

    def notify_executed(self, task_id: int) -> Task:
        """The robot completed the task: ongoing -> completed, finished_at set."""
        with self._lock:
            task = check_notified(self._tasks, task_id, TaskStatus.ONGOING)
            change = TaskChange(self._clock(), None)
            self._custody.delivered(change, task)
            self._planner.executed(change, task)
            self._commit(change)
            return task.copy()

    def notify_return(self, task_id: int, reason: str) -> Task:
        """The robot gives up waiting for the recipient of its loaded secure task (`reason`):
        it takes the item back to where it was loaded ("returning")."""
        with self._lock:
            task = check_notified(self._tasks, task_id, TaskStatus.ONGOING)
            change = TaskChange(self._clock(), None)
            self._custody.send_back(change, task, str(reason))
            self._commit(change)
            return task.copy()

    def notify_returned(self, task_id: int) -> Task:
        """The robot is back at the origin of its returning task: ongoing -> returned (the
        drawer stays locked)."""
        with self._lock:
            task = check_notified(self._tasks, task_id, TaskStatus.ONGOING)
            change = TaskChange(self._clock(), None)
            self._custody.returned(change, task)
            self._commit(change)
            return task.copy()

    def notify_failed(self, task_id: int, reason: str) -> Task:
        """The robot gave up on the task: ongoing -> failed with `reason`."""
        with self._lock:
            task = check_notified(self._tasks, task_id, TaskStatus.ONGOING)
            change = TaskChange(self._clock(), None)
            self._planner.failed(change, task, str(reason))
            self._commit(change)
            return task.copy()

    # ------------------------------------------------------------------------------ queries
    def tasks(self) -> list[Task]:
        """Copies of every task, in id order (including tasks of robots no longer configured)."""
        with self._lock:
            return [self._tasks[i].copy() for i in sorted(self._tasks)]

    def task(self, task_id: int) -> Task:
        """A copy of one task; an unknown id is `TaskRejected` (field task_id)."""
        with self._lock:
            return check_task_id(self._tasks, task_id).copy()

    def queue(self, robot: str) -> list[Task]:
        """Copies of the robot's pending tasks, in execution order (waiting ones promoted)."""
        with self._lock:
            return [t.copy() for t in self._order(check_robot(self._config, robot))]

    def queue_sequence(self, task_id: int) -> int | None:
        """A pending task's sequence number in its queue (None if not queued)."""
        with self._lock:
            task = check_task_id(self._tasks, task_id)
            queue = self._queues.get(task.robot_name)
            return queue.sequence_of(task.id) if queue is not None and task.id in queue else None

    def ongoing(self, robot: str) -> Task | None:
        """A copy of the robot's ongoing task, or None."""
        with self._lock:
            task = self._ongoing[check_robot(self._config, robot)]
            return task.copy() if task is not None else None

    def finished(self, robot: str) -> list[Task]:
        """Copies of the robot's completed, cancelled and failed tasks, oldest finish first."""
        with self._lock:
            robot = check_robot(self._config, robot)
            done = [t for t in self._tasks.values() if t.robot_name == robot and t.status.is_final]
            done.sort(key=lambda t: (t.finished_at if t.finished_at is not None else -math.inf,
                                     t.id))
            return [t.copy() for t in done]

    def is_out_of_service(self, name: str) -> bool:
        with self._lock:
            return check_robot(self._config, name) in self._out_of_service

    @property
    def out_of_service_robots(self) -> frozenset[str]:
        return frozenset(self._out_of_service)

    def is_paused(self, name: str) -> bool:
        with self._lock:
            return check_robot(self._config, name) in self._paused

    @property
    def paused_robots(self) -> frozenset[str]:
        return frozenset(self._paused)

    @property
    def emergency_stopped(self) -> bool:
        return self._estop

    @property
    def now_s(self) -> float:
        """The fleet clock now [s]."""
        return self._clock()

    @property
    def robots(self) -> tuple[str, ...]:
        """Robot names, in configuration order."""
        return tuple(self._config.robots)

    @property
    def stations(self) -> tuple[str, ...]:
        """Station ids, in configuration order."""
        return tuple(self._config.stations)

    @property
    def task_types(self) -> tuple[str, ...]:
        return self._config.task_types

    @property
    def config(self) -> FleetConfig:
        return self._config

    def audit_rows(self, task_id: int | None = None) -> list[AuditRow]:
        """The audit trail (see `TaskStore.audit_rows`)."""
        return self._store.audit_rows(task_id)

    # ------------------------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Close the store."""
        with self._lock:
            self._store.close()

    def __enter__(self) -> TaskManager:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


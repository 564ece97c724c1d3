"""`ScheduleBook`: the task manager's recurring schedules, and how each change to them is planned
into a `TaskChange` (the new version to store, its event, the step that applies it in memory).

Like `fsm.task_plans`, it changes nothing itself: the manager validates, the store commits the
change, then the planned steps run. A run's advance of `next_at_s` is planned into the same
change as the task the run creates, so both are committed together or not at all.

Two ways a run is not made, on purpose: runs that fall while a schedule is paused are skipped
(resuming starts from the next run to come), while runs missed because the manager was not
running are all made when it starts again (`next_at_s` is stored; a restart never skips).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

from fsm.config.errors import ConfigError, TaskRejected
from fsm.schedules import Schedule, run_after, run_at_or_after
from fsm.task_change import TaskChange
from fsm.task_store import TaskStore

__all__ = ["ScheduleBook", "STATE_NEXT_SCHEDULE_ID"]

STATE_NEXT_SCHEDULE_ID = "next_schedule_id"
"""Fleet-state key of the id the next schedule takes (ids are never reused, even after a delete,
so a task's `schedule_id` never points at another schedule)."""


class ScheduleBook:
    """Schedules by id, and the next free id."""

    def __init__(self, stored: Iterable[Schedule] = (), next_id: int = 1) -> None:
        self._schedules: dict[int, Schedule] = {s.id: s for s in stored}
        self._next_id = max([next_id, *(i + 1 for i in self._schedules)])

    @classmethod
    def from_store(cls, store: TaskStore) -> ScheduleBook:
        """The schedules a store holds (a damaged id counter is a `ConfigError` naming the store)."""
        next_id = store.state(STATE_NEXT_SCHEDULE_ID, 1)
        if isinstance(next_id, bool) or not isinstance(next_id, int) or next_id < 1:
            raise ConfigError("damaged task store: must be an integer >= 1", file=store.path,
                              field=f"meta.state.{STATE_NEXT_SCHEDULE_ID}")
        return cls(store.load_schedules(), next_id)

    def all(self) -> list[Schedule]:
        """Every schedule, in id order."""
        return [self._schedules[i] for i in sorted(self._schedules)]

    def get(self, schedule_id: object) -> Schedule:
        """The schedule with this id; else `TaskRejected` naming the field schedule_id."""
        if isinstance(schedule_id, bool) or not isinstance(schedule_id, int):
            raise TaskRejected(f"must be a schedule id (an integer), got {schedule_id!r}", field="schedule_id")
        schedule = self._schedules.get(schedule_id)
        if schedule is None:
            raise TaskRejected(f"no schedule with id {schedule_id}", field="schedule_id")
        return schedule

    @property
    def any_active(self) -> bool:
        """Some schedule is unpaused and has a run to come."""
        return any(s.active for s in self._schedules.values())

    def next_due(self, now_s: float) -> Schedule | None:
        """The schedule whose run is due earliest at `now_s` (ties: lowest id), or None."""
        due = [s for s in self._schedules.values() if s.is_due(now_s)]
        return min(due, key=lambda s: (s.next_at_s, s.id)) if due else None

    # -- planning ------------------------------------------------------------------------------
    def _plan(self, change: TaskChange, schedule: Schedule | None, schedule_id: int) -> None:
        change.schedules[schedule_id] = schedule

        def step() -> None:
            if schedule is None:
                self._schedules.pop(schedule_id, None)
            else:
                self._schedules[schedule_id] = schedule
        change.apply.append(step)

    def plan_add(self, change: TaskChange, draft: Schedule) -> Schedule:
        """A new schedule from `draft` (its id and next run filled in here; the first run is the
        first at or after now: runs before it was added are not made)."""
        schedule = dataclasses.replace(draft, id=self._next_id, paused=False)
        schedule = schedule.with_next(run_at_or_after(schedule, change.time_s))
        change.state = {STATE_NEXT_SCHEDULE_ID: schedule.id + 1}
        self._plan(change, schedule, schedule.id)
        change.schedule_event("schedule_added", schedule, schedule.describe())
        change.apply.append(lambda: setattr(self, "_next_id", schedule.id + 1))
        return schedule

    def plan_pause(self, change: TaskChange, schedule: Schedule, paused: bool) -> Schedule:
        """Pause, or resume from the first run at or after now (the paused runs are skipped)."""
        version = dataclasses.replace(schedule, paused=paused)
        if not paused and schedule.next_at_s is not None:
            version = version.with_next(run_at_or_after(schedule, change.time_s))
        self._plan(change, version, schedule.id)
        change.schedule_event("schedule_paused" if paused else "schedule_resumed", version, version.describe())
        return version

    def plan_delete(self, change: TaskChange, schedule: Schedule) -> None:
        """Remove the schedule (the tasks it made stay as they are)."""
        self._plan(change, None, schedule.id)
        change.schedule_event("schedule_deleted", schedule, schedule.describe())

    def plan_run(self, change: TaskChange, schedule: Schedule, skipped: str | None = None) -> Schedule:
        """The due run of `schedule` is made (or `skipped`, with the reason): its next run moves on."""
        assert schedule.next_at_s is not None, "only a due schedule runs"
        version = schedule.with_next(run_after(schedule, schedule.next_at_s))
        self._plan(change, version, schedule.id)
        if skipped is not None:
            change.schedule_event("schedule_skipped", version,
                                  f"{schedule.label()}: the run due at {schedule.next_at_s:g} s was not "
                                  f"assigned: {skipped}")
        return version

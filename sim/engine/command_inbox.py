"""The commands stage: operator commands queued from any thread, applied at the start of a step."""

from __future__ import annotations

import logging
import queue
from concurrent.futures import Future
from typing import Any

from fsm.config.errors import TaskRejected
from fsm.custody import PinResult
from fsm.dispatch import TravelTime
from fsm.roles import Roles
from fsm.schedules import Schedule
from fsm.task import Task
from fsm.task_manager import TaskManager
from sim.contract import commands as cmds

log = logging.getLogger(__name__)


def apply_command(manager: TaskManager, command: cmds.Command,
                  travel_s: TravelTime | None = None) -> Task | Schedule | str | Roles | PinResult | None:
    """Carry out one command on the task manager; the Task for assign/cancel/reprioritise/
    reassign, the Schedule for a schedule command, the operator's name for an acknowledged
    alert, the new roles for ChangeRoles, the `PinResult` of a PIN entry. `travel_s` serves
    "any robot"."""
    if isinstance(command, cmds.AssignTask):
        deadline = None if command.deadline_in_s is None else manager.now_s + command.deadline_in_s
        return manager.assign(command.robot, command.station, command.priority, command.task_type,
                              command.wait_time_s, travel_s=travel_s, deadline_s=deadline,
                              secure=command.secure, pin=command.pin)
    if isinstance(command, cmds.EnterPin):
        return manager.enter_pin(command.robot, command.pin, command.who)
    if isinstance(command, cmds.CancelTask):
        return manager.cancel(command.task_id)
    if isinstance(command, cmds.Reprioritise):
        return manager.reprioritise(command.task_id, command.priority)
    if isinstance(command, cmds.ReassignTask):
        return manager.reassign(command.task_id, command.robot)
    if isinstance(command, cmds.AddSchedule):
        return manager.add_schedule(command.robot, command.station, command.priority, command.task_type,
                                    command.wait_time_s, every_s=command.every_s, from_s=command.from_s,
                                    until_s=command.until_s)
    if isinstance(command, cmds.SetSchedulePaused):
        return (manager.pause_schedule if command.paused else manager.resume_schedule)(command.schedule_id)
    if isinstance(command, cmds.DeleteSchedule):
        return manager.delete_schedule(command.schedule_id)
    if isinstance(command, cmds.AcknowledgeAlert):
        return manager.acknowledge(command.reason, robot=command.robot, task_id=command.task_id)
    if isinstance(command, cmds.ChangeRoles):
        try:
            roles = Roles.of(command.supervisors, command.operators)
        except ValueError as exc:
            raise TaskRejected(str(exc), field="roles") from None
        return manager.change_roles(roles)
    if isinstance(command, cmds.SetOutOfService):
        manager.set_out_of_service(command.robot, command.out_of_service, travel_s=travel_s)
    elif isinstance(command, cmds.PauseRobot):
        manager.pause_robot(command.robot)
    elif isinstance(command, cmds.ResumeRobot):
        manager.resume_robot(command.robot)
    elif isinstance(command, cmds.EmergencyStop):
        manager.emergency_stop()
    elif isinstance(command, cmds.ReleaseEmergencyStop):
        manager.release_emergency_stop(command.reason)
    else:
        raise TypeError(f"unknown command {command!r}")
    return None


class CommandInbox:
    """A thread-safe queue of (command, Future); the owner thread applies them all at once."""

    def __init__(self, manager: TaskManager, travel_s: TravelTime | None = None) -> None:
        self._manager = manager
        self._travel_s = travel_s
        self._queue: queue.Queue[tuple[cmds.Command, Future[Any]]] = queue.Queue()

    def submit(self, command: cmds.Command) -> Future[Any]:
        """Queue a command (any thread); its Future resolves when the owner applies it."""
        future: Future[Any] = Future()
        self._queue.put((command, future))
        return future

    def apply_all(self) -> None:
        """Apply every queued command (owner thread); a rejected one fails its Future only."""
        while True:
            try:
                command, future = self._queue.get_nowait()
            except queue.Empty:
                return
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(apply_command(self._manager, command, self._travel_s))
            except TaskRejected as exc:
                future.set_exception(exc)
            except Exception as exc:  # a bug must not kill the loop; the caller sees it
                log.exception("command %r failed", command)
                future.set_exception(exc)

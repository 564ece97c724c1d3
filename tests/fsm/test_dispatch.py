"""'Any robot' dispatch (fsm.dispatch) and the task manager's any robot, reassign, out of service
and acknowledge."""

from __future__ import annotations

import math

import pytest

from fsm.config.errors import TaskRejected
from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.dispatch import choose_robot, estimate_finish_s, tasks_ahead
from fsm.task import Task, TaskStatus
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore

STATION_X_M = {"pharmacy": 0.0, "lab": 10.0, "ward_a": 30.0, "attic": 99.0}


def line_travel(positions: dict[str, float], speed_mps: float = 1.0, unreachable: frozenset = frozenset()):
    """Trips along a line: robots start at `positions` [m], stations at STATION_X_M."""

    def travel(robot: str, origin: str | None, goal: str) -> float:
        if goal in unreachable:
            return math.inf
        x0 = positions[robot] if origin is None else STATION_X_M[origin]
        return abs(STATION_X_M[goal] - x0) / speed_mps
    return travel


def task(task_id: int, goal: str, priority: int = 5, robot: str = "r1", wait: float | None = None,
         status: TaskStatus = TaskStatus.PENDING) -> Task:
    return Task(task_id, goal, "delivery", robot, priority, wait, status)


def test_only_tasks_of_the_same_or_higher_priority_run_before_a_new_one():
    queue = [task(2, "lab", 9), task(3, "ward_a", 5), task(4, "lab", 1)]
    ongoing = task(1, "pharmacy", 5, status=TaskStatus.ONGOING)
    assert [t.id for t in tasks_ahead(ongoing, queue, 5)] == [1, 2, 3]
    assert [t.id for t in tasks_ahead(None, queue, 9)] == [2]


def test_the_estimate_chains_trips_and_waits_from_where_the_robot_is():
    travel = line_travel({"r1": 5.0})
    ahead = [task(1, "lab", wait=4.0)]  # 5 m to the lab, wait 4 s, 20 m on to ward_a, wait 2 s
    assert estimate_finish_s("r1", ahead, "ward_a", 2.0, travel) == pytest.approx(5 + 4 + 20 + 2)


def test_an_idle_far_robot_can_beat_a_near_busy_one_and_the_choice_explains_itself():
    travel = line_travel({"r1": 0.0, "r2": 40.0})
    busy = [task(1, "ward_a", 7), task(2, "pharmacy", 6)]  # r1: 30 + 30 more before the new task
    choice = choose_robot({"r1": (None, busy), "r2": (None, [])}, "lab", 5, None, travel)
    assert choice.robot == "r2" and choice.finish_s == pytest.approx(30.0)
    assert dict(choice.estimates)["r1"] == pytest.approx(30 + 30 + 10)
    assert choice.explanation() == "any robot: r2 finishes soonest (30 s; r1 70 s)"
    # a lower-priority queue does not delay an urgent task: r1 wins again
    assert choose_robot({"r1": (None, busy), "r2": (None, [])}, "lab", 8, None, travel).robot == "r1"


def test_ties_go_to_the_first_robot_and_no_reachable_robot_is_none():
    travel = line_travel({"r1": 0.0, "r2": 20.0})
    assert choose_robot({"r1": (None, []), "r2": (None, [])}, "lab", 5, None, travel).robot == "r1"
    blocked = line_travel({"r1": 0.0, "r2": 20.0}, unreachable=frozenset({"attic"}))
    assert choose_robot({"r1": (None, []), "r2": (None, [])}, "attic", 5, None, blocked) is None


# --- the task manager ---------------------------------------------------------------------------
def make_manager(store: TaskStore | None = None, robots=("r1", "r2", "r3")) -> TaskManager:
    stations = {s: Station(s, x, 0.0, None, s.title()) for s, x in STATION_X_M.items()}
    config = FleetConfig(stations, {r: RobotSpec(r, "tiago_base", "pharmacy") for r in robots},
                         ("delivery",))
    return TaskManager(config, store, clock=lambda: 50.0, operator="alice")


@pytest.fixture
def travel():
    return line_travel({"r1": 0.0, "r2": 12.0, "r3": 35.0})


def test_any_robot_goes_to_the_soonest_and_the_event_and_audit_say_why(travel):
    manager = make_manager()
    events = []
    manager.subscribe(events.append)
    made = manager.assign(None, "lab", 5, "delivery", travel_s=travel)
    assert made.robot_name == "r2" and [t.id for t in manager.queue("r2")] == [made.id]
    assert events[-1].kind == "assigned" and events[-1].detail.startswith("any robot: r2 finishes soonest (2 s;")
    assert manager.audit_rows(made.id)[-1].detail == events[-1].detail


def test_out_of_service_refuses_tasks_starts_none_and_offers_its_queue_to_the_others(travel):
    manager = make_manager()
    first = manager.assign("r2", "lab", 5, "delivery")
    second = manager.assign("r2", "ward_a", 5, "delivery")
    moved = manager.set_out_of_service("r2", True, travel_s=travel)
    assert {t.id: t.robot_name for t in moved} == {first.id: "r1", second.id: "r3"}
    assert manager.queue("r2") == [] and manager.is_out_of_service("r2")
    assert "r2 out of service; any robot: r1" in manager.audit_rows(first.id)[-1].detail
    with pytest.raises(TaskRejected, match="r2 is out of service") as info:
        manager.assign("r2", "lab", 5, "delivery")
    assert info.value.field == "robot"
    assert manager.assign(None, "lab", 5, "delivery", travel_s=travel).robot_name != "r2"
    assert manager.next_task("r2") is None
    manager.set_out_of_service("r2", False)
    assert not manager.is_out_of_service("r2")
    assert manager.assign("r2", "lab", 5, "delivery").robot_name == "r2"


def test_a_task_no_other_robot_can_take_stays_queued():
    manager = make_manager(robots=("r1", "r2"))
    stuck = manager.assign("r1", "attic", 5, "delivery")
    travel = line_travel({"r1": 0.0, "r2": 12.0}, unreachable=frozenset({"attic"}))
    assert manager.set_out_of_service("r1", True, travel_s=travel) == []
    assert [t.id for t in manager.queue("r1")] == [stuck.id]


def test_out_of_service_survives_a_restart(tmp_path, travel):
    path = tmp_path / "tasks.sqlite3"
    manager = make_manager(TaskStore(path))
    manager.set_out_of_service("r3", True, travel_s=travel)
    manager.close()
    again = make_manager(TaskStore(path))
    assert again.out_of_service_robots == {"r3"}
    again.close()


def test_reassign_moves_only_a_pending_task_to_another_robot(travel):
    manager = make_manager()
    t = manager.assign("r1", "lab", 5, "delivery")
    moved = manager.reassign(t.id, "r3")
    assert moved.robot_name == "r3" and manager.queue("r1") == [] and [x.id for x in manager.queue("r3")] == [t.id]
    with pytest.raises(TaskRejected, match="already r3's"):
        manager.reassign(t.id, "r3")
    manager.cancel(t.id)
    with pytest.raises(TaskRejected, match="only a pending task"):
        manager.reassign(t.id, "r1")


def test_acknowledge_writes_an_audit_row_naming_the_operator():
    manager = make_manager()
    assert manager.acknowledge("task failed: no path", robot="r1", task_id=7) == "alice"
    row = manager.audit_rows()[-1]
    assert (row.action, row.operator, row.robot, row.task_id, row.detail) == (
        "acknowledged", "alice", "r1", 7, "task failed: no path")

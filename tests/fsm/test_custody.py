"""Chain of custody in the core (issue 13): secure tasks, the PIN and its hash, awaiting the
recipient, returns, and the custody records, on the real Fleet (task manager + state machines)."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from pathlib import Path

import pytest

from fsm.config.errors import ConfigError, TaskRejected
from fsm.config.fleet_config import FleetConfig, RobotSpec, Station, parse_secure_task_types, parse_task_types
from fsm.custody import MAX_PIN_TRIES, check_pin, hash_pin, verify_pin
from fsm.fleet import Fleet
from fsm.robot_states import EXECUTING_GOAL, NAVIGATE_TO_GOAL, WAIT_FOR_GOAL
from fsm.task import TaskStatus
from fsm.task_store import TaskStore

PIN = "4711"
ROBOT = "tiago_1"


@pytest.fixture
def config() -> FleetConfig:
    stations = {s: Station(s, float(i), 0.0, None, s) for i, s in enumerate(("pharmacy", "ward_a", "lab"))}
    robots = {r: RobotSpec(r, "tiago_base", "pharmacy") for r in (ROBOT, "tiago_2")}
    return FleetConfig(stations=stations, robots=robots, task_types=("delivery", "medication"),
                       secure_task_types=frozenset({"medication"}))


@pytest.fixture
def fleet(config: FleetConfig) -> Iterator[Fleet]:
    with Fleet(config, custody_timeout_s=60.0) as f:
        f.manager.set_station_locator(lambda robot: "pharmacy")
        yield f


def _custody(fleet: Fleet, task_id: int) -> list[str]:
    return [r.action.removeprefix("custody.") for r in fleet.manager.audit_rows(task_id)
            if r.action.startswith("custody.")]


def _deliver_to_station(fleet: Fleet, wait: float | None = 2.0, t: float = 1.0) -> int:
    task = fleet.manager.assign(ROBOT, "ward_a", 5, "medication", wait_time=wait, pin=PIN)
    fleet.tick(t)
    fleet.robots[ROBOT].arrived()
    return task.id


# ---- the PIN ---------------------------------------------------------------------------------
@pytest.mark.parametrize("pin", ["123", "123456789", "12a4", "١٢٣٤", 1234, None, True])
def test_a_pin_is_4_to_8_digits(pin: object) -> None:
    with pytest.raises(TaskRejected) as info:
        check_pin(pin)
    assert info.value.field == "pin" and "4 to 8 digits" in str(info.value)
    if isinstance(pin, str):
        assert pin not in str(info.value)


def test_the_hash_is_salted_and_verifies() -> None:
    first, second = hash_pin(PIN), hash_pin(PIN)
    assert first != second and PIN not in first
    assert first.startswith("pbkdf2$")
    assert verify_pin(PIN, first) and verify_pin(PIN, second)
    assert not verify_pin("4712", first)
    assert not verify_pin(PIN, "garbage") and not verify_pin(PIN, None)


def test_two_tasks_with_one_pin_store_different_hashes_and_never_the_pin(
        config: FleetConfig, tmp_path: Path, caplog: pytest.LogCaptureFixture) -> None:
    db = tmp_path / "tasks.db"
    caplog.set_level(logging.DEBUG)
    with Fleet(config, TaskStore(db)) as fleet:
        a = fleet.manager.assign(ROBOT, "ward_a", 5, "medication", pin=PIN)
        b = fleet.manager.assign("tiago_2", "lab", 5, "delivery", secure=True, pin=PIN)
        assert a.secure and b.secure
        assert a.pin_hash and b.pin_hash and a.pin_hash != b.pin_hash
        assert "pin" not in a.to_json().lower().replace("pinhash", "")
    for path in tmp_path.iterdir():
        assert PIN.encode() not in path.read_bytes(), path
    assert PIN not in caplog.text


def test_a_secure_task_needs_a_pin_and_a_plain_one_takes_none(fleet: Fleet) -> None:
    manager = fleet.manager
    with pytest.raises(TaskRejected, match="medication' is secure") as info:
        manager.assign(ROBOT, "ward_a", 5, "medication")
    assert info.value.field == "pin"
    with pytest.raises(TaskRejected, match="only a secure task") as info:
        manager.assign(ROBOT, "ward_a", 5, "delivery", pin=PIN)
    with pytest.raises(TaskRejected, match="4 to 8 digits"):
        manager.assign(ROBOT, "ward_a", 5, "medication", pin="12")
    plain = manager.assign(ROBOT, "ward_a", 5, "medication", secure=False)
    assert not plain.secure and plain.pin_hash is None
    assert manager.tasks() == [plain]


def test_a_secure_task_type_cannot_be_scheduled(fleet: Fleet) -> None:
    with pytest.raises(TaskRejected, match="'medication' is secure and cannot be scheduled") as info:
        fleet.manager.add_schedule(None, "ward_a", 5, "medication", every_s=60.0)
    assert info.value.field == "task_type"
    assert fleet.manager.add_schedule(None, "ward_a", 5, "delivery", every_s=60.0).task_type == "delivery"


def test_task_types_file_marks_secure_types() -> None:
    data = ["delivery", {"name": "medication", "secure": True}, {"name": "lab_sample"}]
    assert parse_task_types(data) == ("delivery", "medication", "lab_sample")
    assert parse_secure_task_types(data) == {"medication"}
    with pytest.raises(ConfigError) as info:
        parse_task_types(["delivery", {"name": "medication", "secure": "yes"}], "types.yaml")
    assert str(info.value) == "types.yaml: task_types[1].secure: must be true or false, got 'yes'"


# ---- delivery --------------------------------------------------------------------------------
def test_the_right_pin_completes_it_with_records_loaded_awaiting_authenticated_delivered(fleet: Fleet) -> None:
    task_id = _deliver_to_station(fleet, wait=2.0)
    robot, manager = fleet.robots[ROBOT], fleet.manager
    assert manager.task(task_id).origin == "pharmacy"
    fleet.tick(30.0)
    assert robot.state == EXECUTING_GOAL and robot.awaiting_recipient
    assert "awaiting recipient" in (robot.custody_status or "")
    assert manager.awaiting_recipient(ROBOT)
    result = manager.enter_pin(ROBOT, PIN, who="nurse_ada")
    assert result.accepted and "accepted" in result.message
    assert not manager.awaiting_recipient(ROBOT)
    fleet.tick(31.0)
    assert manager.task(task_id).status is TaskStatus.ONGOING  # its 2 s wait runs from the PIN
    fleet.tick(32.5)
    assert manager.task(task_id).status is TaskStatus.COMPLETED
    assert robot.state == WAIT_FOR_GOAL
    assert _custody(fleet, task_id) == ["loaded", "awaiting_recipient", "authenticated", "delivered"]
    rows = {r.action: r for r in manager.audit_rows(task_id)}
    assert rows["custody.loaded"].detail == "station pharmacy"
    assert rows["custody.authenticated"].operator == "nurse_ada"
    assert rows["custody.delivered"].operator == "nurse_ada"
    assert rows["custody.awaiting_recipient"].detail == "station ward_a"
    assert [r.fleet_time_s for r in manager.audit_rows(task_id) if r.action == "custody.authenticated"] == [30.0]


def test_pin_entry_needs_a_robot_awaiting_a_recipient(fleet: Fleet) -> None:
    manager = fleet.manager
    with pytest.raises(TaskRejected, match="not awaiting a recipient"):
        manager.enter_pin(ROBOT, PIN)
    manager.assign(ROBOT, "ward_a", 5, "medication", pin=PIN)
    fleet.tick(1.0)  # on its way
    with pytest.raises(TaskRejected, match="not awaiting a recipient"):
        manager.enter_pin(ROBOT, PIN)


# ---- returns ---------------------------------------------------------------------------------
def test_three_wrong_pins_send_the_item_back_to_its_origin(fleet: Fleet) -> None:
    task_id = _deliver_to_station(fleet)
    robot, manager = fleet.robots[ROBOT], fleet.manager
    results = [manager.enter_pin(ROBOT, pin, who="visitor") for pin in ("0000", "1111")]
    assert [(r.accepted, r.tries_left, r.returning) for r in results] == [(False, 2, False), (False, 1, False)]
    assert results[0].message == f"wrong PIN: 2 of {MAX_PIN_TRIES} tries left"
    last = manager.enter_pin(ROBOT, "2222", who="visitor")
    assert (last.accepted, last.tries_left, last.returning) == (False, 0, True)
    assert robot.state == NAVIGATE_TO_GOAL and robot.current_goal_id == "pharmacy"
    assert "drawer locked" in (robot.custody_status or "")
    with pytest.raises(TaskRejected):  # no longer awaiting: the right PIN is too late
        manager.enter_pin(ROBOT, PIN)
    fleet.tick(40.0)
    robot.arrived()  # back at the pharmacy
    task = manager.task(task_id)
    assert task.status is TaskStatus.RETURNED and task.reason == "returning to pharmacy: 3 wrong PINs"
    assert robot.state == WAIT_FOR_GOAL
    assert "drawer locked" in (robot.history[-1].cause or "")
    assert robot.holds_returned_item and robot.custody_status == f"task {task_id} returned to pharmacy, drawer locked"
    fleet.manager.assign(ROBOT, "lab", 5, "delivery")
    fleet.tick(41.0)
    assert not robot.holds_returned_item and robot.custody_status is None
    assert _custody(fleet, task_id) == ["loaded", "awaiting_recipient", "pin_rejected", "pin_rejected",
                                        "pin_rejected", "returned"]


def test_no_recipient_within_the_timeout_returns_it(fleet: Fleet) -> None:
    task_id = _deliver_to_station(fleet, t=1.0)
    robot = fleet.robots[ROBOT]
    fleet.tick(60.9)
    assert robot.awaiting_recipient
    fleet.tick(61.0)  # 60 s after arriving
    assert robot.state == NAVIGATE_TO_GOAL and robot.current_goal_id == "pharmacy"
    assert fleet.manager.task(task_id).reason == "returning to pharmacy: no recipient within 60 s"
    robot.arrived()
    assert fleet.manager.task(task_id).status is TaskStatus.RETURNED


def test_cancelling_a_loaded_secure_task_returns_it_and_before_loading_cancels_it(fleet: Fleet) -> None:
    manager, robot = fleet.manager, fleet.robots[ROBOT]
    first = manager.assign(ROBOT, "ward_a", 5, "medication", pin=PIN)
    queued = manager.assign(ROBOT, "lab", 5, "medication", pin=PIN)
    assert manager.cancel(queued.id).status is TaskStatus.CANCELLED  # not loaded yet: a plain cancel
    fleet.tick(1.0)
    assert robot.state == NAVIGATE_TO_GOAL and robot.current_goal_id == "ward_a"
    after = manager.cancel(first.id)
    assert after.status is TaskStatus.ONGOING and after.reason == "returning to pharmacy: cancelled by operator"
    assert robot.state == NAVIGATE_TO_GOAL and robot.current_goal_id == "pharmacy"
    with pytest.raises(TaskRejected, match="already going back"):
        manager.cancel(first.id)
    robot.arrived()
    assert manager.task(first.id).status is TaskStatus.RETURNED
    assert _custody(fleet, first.id) == ["loaded", "returned"]
    assert _custody(fleet, queued.id) == []


def test_a_loaded_secure_task_is_not_preempted_nor_moved(fleet: Fleet) -> None:
    manager, robot = fleet.manager, fleet.robots[ROBOT]
    secure = manager.assign(ROBOT, "ward_a", 3, "medication", pin=PIN)
    fleet.tick(1.0)
    manager.assign(ROBOT, "lab", 9, "delivery")
    assert robot.current_task_id == secure.id
    assert manager.task(secure.id).status is TaskStatus.ONGOING


def test_without_a_locator_the_origin_is_the_robots_last_station(config: FleetConfig) -> None:
    with Fleet(config) as fleet:
        robot = fleet.robots[ROBOT]
        first = fleet.manager.assign(ROBOT, "lab", 5, "delivery")
        fleet.tick(1.0)
        robot.arrived()
        fleet.tick(2.0)
        assert fleet.manager.task(first.id).status is TaskStatus.COMPLETED
        secure = fleet.manager.assign(ROBOT, "ward_a", 5, "medication", pin=PIN)
        fleet.tick(3.0)
        assert fleet.manager.task(secure.id).origin == "lab"

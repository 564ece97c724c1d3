"""Roles (issue 13): the supervisor-only actions are refused to an operator in the core (audited
with the role, nothing changed), allowed to a supervisor; the roles file and its errors; the
emergency-stop release holds every robot until it is resumed."""

from __future__ import annotations

import pytest

from fsm.config.errors import ConfigError, TaskRejected
from fsm.config.fleet_config import FleetConfig, RobotSpec, Station
from fsm.fleet import Fleet
from fsm.robot_states import EMERGENCY_STOP, NAVIGATE_TO_GOAL, PAUSED, WAIT_FOR_GOAL
from fsm.roles import Action, NotPermitted, Role, Roles, load_roles, may
from fsm.task import Task, TaskStatus
from fsm.task_manager import HELD_AFTER_RELEASE, TaskManager
from fsm.task_store import TaskStore

ROLES = Roles.of(supervisors=["bob"], operators=["alice"])
REFUSAL = "(you are alice, an operator; supervisors: bob)"


def make_config(robots=("r1", "r2")) -> FleetConfig:
    stations = {s: Station(s, float(i), 0.0, None, s.title()) for i, s in enumerate(("pharmacy", "lab", "ward_a"))}
    return FleetConfig(stations, {r: RobotSpec(r, "tiago_base", "pharmacy") for r in robots},
                       ("delivery", "medication"))


@pytest.fixture
def managers():
    made: list[TaskManager] = []

    def make(user: str, roles: Roles | None = ROLES, store: TaskStore | None = None) -> TaskManager:
        manager = TaskManager(make_config(), store, clock=lambda: 50.0, operator=user, roles=roles)
        made.append(manager)
        return manager
    yield make
    for m in made:
        m.close()


def refusals(manager: TaskManager) -> list[tuple[str, str | None, str | None, str | None]]:
    return [(r.action, r.operator, r.role, r.detail) for r in manager.audit_rows() if r.action == "refused"]


# --- policy --------------------------------------------------------------------------------------
def test_policy_supervisor_may_everything_operator_none_of_the_listed() -> None:
    assert all(may(Role.SUPERVISOR, a) for a in Action)
    assert not any(may(Role.OPERATOR, a) for a in Action)
    assert ROLES.role_of("bob") is Role.SUPERVISOR and ROLES.role_of("alice") is Role.OPERATOR
    assert ROLES.role_of("zoe") is Role.OPERATOR  # not listed: least privilege
    assert Roles().role_of("anyone") is Role.SUPERVISOR  # no roles file: as before roles existed


# --- refused to an operator ------------------------------------------------------------------------
def test_operator_cannot_release_the_emergency_stop(managers) -> None:
    m = managers("alice")
    m.emergency_stop()
    with pytest.raises(NotPermitted) as info:
        m.release_emergency_stop("corridor clear")
    assert str(info.value) == f"only a supervisor may release the emergency stop {REFUSAL}"
    assert m.emergency_stopped
    assert refusals(m) == [("refused", "alice", "operator", str(info.value))]
    assert [(r.action, r.role) for r in m.audit_rows()] == [("emergency_stop", "operator"),
                                                             ("refused", "operator")]


def test_operator_cannot_set_priority_9(managers) -> None:
    m = managers("alice")
    with pytest.raises(NotPermitted, match=r"^only a supervisor may set a task to priority 9 \(STAT\) \(you"):
        m.assign("r1", "lab", 9, "delivery")
    assert m.tasks() == []
    task = m.assign("r1", "lab", 8, "delivery")  # below 9 is fine
    with pytest.raises(NotPermitted):
        m.reprioritise(task.id, 9)
    assert m.task(task.id).priority == 8
    assert [r[0:3] for r in refusals(m)] == [("refused", "alice", "operator")] * 2
    assert [r.task_id for r in m.audit_rows() if r.action == "refused"] == [None, task.id]


def test_operator_cannot_cancel_a_secure_task_but_may_cancel_others(managers, tmp_path) -> None:
    store = TaskStore(tmp_path / "t.db")
    store.write(insert=[(Task(1, "lab", "medication", "r1", 5, secure=True, assigned_at=1.0), 1)])
    m = managers("alice", store=store)
    with pytest.raises(NotPermitted, match="only a supervisor may cancel a secure task"):
        m.cancel(1)
    assert m.task(1).status is TaskStatus.PENDING
    plain = m.assign("r2", "lab", 5, "delivery")
    assert m.cancel(plain.id).status is TaskStatus.CANCELLED
    assert [(r.action, r.task_id, r.role) for r in m.audit_rows()][-3:] == [
        ("refused", 1, "operator"), ("assigned", plain.id, "operator"), ("cancelled", plain.id, "operator")]


def test_operator_cannot_take_a_robot_out_of_service(managers) -> None:
    m = managers("alice")
    with pytest.raises(NotPermitted, match="only a supervisor may take a robot out of service"):
        m.set_out_of_service("r1", True)
    assert not m.is_out_of_service("r1")
    assert [(r.action, r.robot) for r in m.audit_rows()] == [("refused", "r1")]


def test_operator_cannot_change_the_roles(managers, tmp_path) -> None:
    m = managers("alice", roles=Roles.of(["bob"], ["alice"], tmp_path / "roles.yaml"))
    with pytest.raises(NotPermitted, match="only a supervisor may change the roles"):
        m.change_roles(Roles.of(["alice"], []))
    assert m.role is Role.OPERATOR and not (tmp_path / "roles.yaml").exists()


# --- allowed to a supervisor -----------------------------------------------------------------------
def test_supervisor_may_do_each_and_the_audit_names_the_role(managers, tmp_path) -> None:
    store = TaskStore(tmp_path / "t.db")
    store.write(insert=[(Task(1, "lab", "medication", "r1", 5, secure=True, assigned_at=1.0), 1)])
    m = managers("bob", store=store)
    stat = m.assign("r2", "lab", 9, "delivery")
    assert stat.priority == 9
    assert m.cancel(1).status is TaskStatus.CANCELLED
    m.set_out_of_service("r1", True)
    assert m.is_out_of_service("r1")
    assert refusals(m) == []
    assert {(r.operator, r.role) for r in m.audit_rows()} == {("bob", "supervisor")}


def test_no_roles_file_means_everyone_is_a_supervisor(managers, tmp_path) -> None:
    roles = load_roles(tmp_path / "missing.yaml")
    assert not roles.configured and roles.path == str(tmp_path / "missing.yaml")
    m = managers("alice", roles=roles)
    assert m.role is Role.SUPERVISOR
    m.assign("r1", "lab", 9, "delivery")
    m.emergency_stop()
    m.release_emergency_stop("drill over")
    assert not m.emergency_stopped


def test_robot_notifications_have_no_role(managers) -> None:
    m = managers("bob")
    task = m.assign("r1", "lab", 5, "delivery")
    m.notify_started(task.id)
    rows = {r.action: (r.operator, r.role) for r in m.audit_rows()}
    assert rows == {"assigned": ("bob", "supervisor"), "started": (None, None)}


def test_supervisor_changes_the_roles_and_the_file_is_saved(managers, tmp_path) -> None:
    path = tmp_path / "cfg" / "roles.yaml"
    m = managers("bob", roles=load_roles(path))
    new = m.change_roles(Roles.of(["bob"], ["alice", "dave"]))
    assert new.path == str(path) and load_roles(path) == Roles.of(["bob"], ["alice", "dave"])
    assert [(r.action, r.detail, r.role) for r in m.audit_rows()] == [
        ("roles_changed", "supervisors: bob; operators: alice, dave", "supervisor")]
    m.change_roles(Roles.of([], ["bob"]))  # a supervisor may demote themself; then they are refused
    assert m.role is Role.OPERATOR
    with pytest.raises(NotPermitted, match=r"you are bob, an operator; supervisors: none"):
        m.assign("r1", "lab", 9, "delivery")


# --- the emergency stop release ------------------------------------------------------------------------
def test_supervisor_releases_with_a_reason_and_robots_stay_stopped_until_resumed(tmp_path) -> None:
    with Fleet(make_config(), TaskStore(tmp_path / "t.db"), roles=ROLES) as fleet:
        m = fleet.manager
        m.operator = "bob"
        first = m.assign("r1", "lab", 5, "delivery")
        fleet.tick(1.0)
        assert fleet.robots["r1"].state == NAVIGATE_TO_GOAL
        m.emergency_stop()
        fleet.tick(2.0)
        assert fleet.states() == {"r1": EMERGENCY_STOP, "r2": EMERGENCY_STOP}
        with pytest.raises(TaskRejected, match="reason: releasing the emergency stop needs a reason"):
            m.release_emergency_stop("  ")
        assert m.emergency_stopped
        m.release_emergency_stop("spill cleaned up")
        assert not m.emergency_stopped
        m.assign("r2", "ward_a", 5, "delivery")
        for t in (3.0, 10.0, 60.0):  # time passes: nothing moves, nothing starts
            fleet.tick(t)
            assert fleet.states() == {"r1": PAUSED, "r2": PAUSED}
            assert m.next_task("r2") is None
        assert m.task(first.id).status is TaskStatus.ONGOING
        m.resume_robot("r1")
        assert fleet.robots["r1"].state == NAVIGATE_TO_GOAL  # back to what the stop interrupted
        assert fleet.robots["r2"].state == PAUSED
        m.resume_robot("r2")
        fleet.tick(61.0)
        assert fleet.robots["r2"].state == NAVIGATE_TO_GOAL
        rows = [(r.action, r.robot, r.detail, r.role) for r in m.audit_rows()
                if r.action in ("robot_paused", "emergency_released")]
        assert rows == [("robot_paused", "r1", HELD_AFTER_RELEASE, "supervisor"),
                        ("robot_paused", "r2", HELD_AFTER_RELEASE, "supervisor"),
                        ("emergency_released", None, "spill cleaned up", "supervisor")]


def test_an_idle_robot_is_held_too_and_a_paused_one_stays_paused() -> None:
    with Fleet(make_config(), roles=None) as fleet:
        m = fleet.manager
        m.pause_robot("r2")
        m.emergency_stop()
        m.release_emergency_stop("fire door checked")
        fleet.tick(1.0)
        assert fleet.states() == {"r1": PAUSED, "r2": PAUSED}
        assert m.paused_robots == {"r1", "r2"}
        m.resume_robot("r1")
        assert fleet.robots["r1"].state == WAIT_FOR_GOAL


# --- the roles file ----------------------------------------------------------------------------------
def test_roles_file_round_trip(tmp_path) -> None:
    path = tmp_path / "roles.yaml"
    path.write_text("supervisors: [bob, carol]\noperators:\n  - alice\n")
    roles = load_roles(path)
    assert (roles.supervisors, roles.operators, roles.configured) == ({"bob", "carol"}, {"alice"}, True)
    assert load_roles(tmp_path / "empty.yaml").configured is False
    (tmp_path / "blank.yaml").write_text("# nobody yet\n")
    assert load_roles(tmp_path / "blank.yaml") == Roles.of()  # a file with no one: all operators


@pytest.mark.parametrize(("text", "expected"), [
    ("supervisors: bob\n", ":1: supervisors: must be a list, got 'bob'"),
    ("supervisors: [bob]\noperators:\n  - alice\n  - 7\n", ":4: operators[1]: must be a user name (text), got 7"),
    ("supervisors: [bob]\noperators: [alice, bob]\n",
     ":2: operators[1]: 'bob' is also listed under supervisors; a user has one role"),
    ("supervisor: [bob]\n", ":1: supervisor: unknown field (allowed: operators, supervisors)"),
    ("- bob\n", ":1: must be a mapping with supervisors and operators, got a list"),
    ("supervisors: [bob\n", ":2: invalid YAML"),
])
def test_bad_roles_file_is_one_line_naming_file_line_and_field(tmp_path, text, expected) -> None:
    path = tmp_path / "roles.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_roles(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(path) + ":") and expected in message, message


# --- schedules (recurring runs) --------------------------------------------------------------------------
def test_a_priority_9_schedule_is_a_supervisors_and_its_runs_need_nobody(managers) -> None:
    m = managers("alice")
    with pytest.raises(NotPermitted, match="only a supervisor may set a task to priority 9"):
        m.add_schedule("r1", "lab", 9, "delivery", every_s=60.0)
    assert m.schedules() == []
    m.add_schedule("r2", "lab", 5, "delivery", every_s=60.0)  # below 9: an operator may
    m.operator = "bob"
    m.add_schedule("r1", "lab", 9, "delivery", every_s=60.0)
    m.operator = "alice"  # the runs are the schedule's, whoever sits at the console
    made = m.run_due_schedules()
    assert sorted((t.robot_name, t.priority) for t in made) == [("r1", 9), ("r2", 5)]
    rows = [(r.action, r.operator, r.role) for r in m.audit_rows() if r.action in ("schedule_added", "assigned")]
    assert ("assigned", "schedule 2", None) in rows and ("assigned", "schedule 1", None) in rows
    assert [r for r in rows if r[0] == "schedule_added"] == [("schedule_added", "alice", "operator"),
                                                             ("schedule_added", "bob", "supervisor")]

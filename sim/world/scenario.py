"""Scenario files (YAML): the map, stations, robots, scheduled tasks and options of one run.

The contract shared by the console, the headless CLI and the tests::

    name: corridor-head-on           # optional (default: the file's stem)
    map: hospital                    # a bundled map name, or a path to a ROS map.yaml (relative to this file)
    stations: [...]                  # optional for a bundled map; adds to / overrides the map's
    robots:
      - {name: tiago_1, model: tiago_base, start: {x: 2.0, y: 1.5, yaw: 0.0}}   # or start: <station id>
    tasks:                           # optional
      - {robot: tiago_1, goal: ward_a, priority: 5, task_type: delivery, wait_time: 3.0, at: 0.0}
      - {robot: any, goal: lab, priority: 7, task_type: delivery}   # the robot that would finish soonest
      - {robot: tiago_1, goal: icu, priority: 9, task_type: delivery, at: 10, deadline: 120}  # due 120 s after release
      - {robot: tiago_2, goal: ward_b, priority: 8, task_type: medication, pin: '0420'}   # secure (its type is)
      - {robot: tiago_2, goal: lab, priority: 5, task_type: delivery, secure: true, pin: '1234'}
    recipients:                      # optional: people who come to a station and enter a PIN
      - {station: ward_b, at: 60.0, pin: '0420', who: nurse_ada}
    schedules:                       # optional: recurring runs (issue 13), each run an ordinary task
      - {every_s: 120, from_s: 0, until_s: 3600, robot: any, goal: ward_a, priority: 5,
         task_type: delivery, wait_time: 10}
    options: {traffic_rules: true, preempt: true, seed: 0, max_sim_time: 900, lidar_rays: coarse, max_wait_s: 900,
              custody_timeout_s: 300}

A task's `deadline` (seconds, > 0) is when it is due, counted from its release (`at`): it is stored
as the absolute sim time `Task.deadline_s`; a task whose ETA passes it raises `late_warning`, and
summary.json says whether it was `late`. `options.max_wait_s` (default 900 s): a task below priority
9 that has waited that long to start goes ahead of every task below 9 in its robot's queue
(`fsm.queue_promotion`); 0 is the paper's strict priority order.

Chain of custody (issue 13, `fsm.custody`): a task of a secure task type (`resources/fleet/
task_types.yaml`), or one with `secure: true`, needs `pin`, the recipient PIN its sender sets: 4 to
8 digits, written in quotes (`'0420'`; a bare number is refused, it would lose leading zeros).
`secure: false` makes a task of a secure type a plain one. Only a salted hash of the PIN reaches
the task store; no PIN is logged or written to any output. A recipient comes to `station` at sim
time `at` and enters `pin` (once) into the robot awaiting a recipient there; if none is there yet
they wait until one is (the first to arrive), or leave after `options.custody_timeout_s`
(default 300 s), which is also how long a robot waits at the station before it takes the item back
to where it was loaded. `who` names them in the custody records (default: "recipient"). A secure
task type cannot be scheduled (nobody would set the PIN of each run).

A schedule makes a task every `every_s` seconds (at least 1) from `from_s` (default 0) up to and
including `until_s` (optional: no later than `max_sim_time`; absent, it runs to the end of the
run); `robot`, `goal`, `priority`, `task_type` and `wait_time` are as for a task (`robot: any` is
chosen at each run). Schedules are added only to a fresh task store, as the tasks are.

Unknown keys are errors, and so is null for a flag (`preempt: null`). Counts and times are bounded
(`fsm.config.limits`): at most MAX_SCENARIO_TASKS tasks, a wait of at most a day, an `at` no later
than `max_sim_time`, at most MAX_LIDAR_RAYS rays. Checks that need the map (stations and starts
inside walls, overlapping starts, unknown models) run when the scenario is resolved against its
world (`sim.world.world_info`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import resources.scenarios as resources_scenarios
from fsm.config.errors import ConfigError, TaskRejected, field_path
from fsm.config.fleet_config import (
    RobotSpec,
    Station,
    bundled_secure_task_types,
    bundled_task_types,
    parse_robots,
    parse_stations,
)
from fsm.config.limits import MAX_LIDAR_RAYS, MAX_SCENARIO_TASKS, MAX_SIM_TIME_S, MAX_WAIT_TIME_S
from fsm.config.yaml_fields import (
    config_error,
    describe,
    expect_list,
    expect_mapping,
    optional,
    optional_int,
    optional_number,
    reject_unknown_keys,
    require,
    require_int,
    require_number,
    require_str,
)
from fsm.config.yaml_source import load_yaml
from fsm.constants import DEFAULT_MAX_WAIT_S, PRIORITY_MAX, PRIORITY_MIN
from fsm.custody import DEFAULT_CUSTODY_TIMEOUT_S, check_pin
from fsm.schedules import MIN_EVERY_S

TOP_LEVEL_KEYS = ("name", "map", "stations", "robots", "tasks", "schedules", "recipients", "options")
TASK_KEYS = ("robot", "goal", "priority", "task_type", "wait_time", "at", "deadline", "secure", "pin")
SCHEDULE_KEYS = ("every_s", "from_s", "until_s", "robot", "goal", "priority", "task_type", "wait_time")
RECIPIENT_KEYS = ("station", "at", "pin", "who")
OPTION_KEYS = ("traffic_rules", "preempt", "seed", "max_sim_time", "lidar_rays", "max_wait_s", "custody_timeout_s")
DEFAULT_RECIPIENT = "recipient"
DEFAULT_MAX_SIM_TIME_S = 900.0
LIDAR_RAY_MODES = ("coarse", "full")
MAX_SEED = 2**63 - 1  # numpy's generators take any int; a CLI seed is an int64 elsewhere too
ANY_ROBOT = "any"
"""A task's `robot: any`: the fleet gives it to the robot that would finish it soonest."""


@dataclass(frozen=True)
class ScheduledTask:
    """A task the scenario assigns by itself at sim time `at_s`."""

    robot: str | None  # None: `robot: any`, chosen when the task is released
    goal: str
    priority: int
    task_type: str
    wait_time_s: float | None
    at_s: float
    line: int | None = None  # where it was written, for error messages
    deadline_s: float | None = None  # due this many seconds after its release; None: no deadline
    secure: bool | None = None  # None: as its task type says
    pin: str | None = field(default=None, repr=False)  # the recipient PIN of a secure task


@dataclass(frozen=True)
class Recipient:
    """Someone who comes to `station` at sim time `at_s` and enters `pin` into the robot awaiting
    a recipient there (see the module docstring)."""

    station: str
    at_s: float
    pin: str = field(repr=False)
    who: str = DEFAULT_RECIPIENT


@dataclass(frozen=True)
class ScenarioSchedule:
    """A recurring run the scenario adds to the fleet at the start (`fsm.schedules.Schedule`)."""

    robot: str | None  # None: `robot: any`, chosen at each run
    goal: str
    priority: int
    task_type: str
    wait_time_s: float | None
    every_s: float  # period [s]
    from_s: float  # sim time of the first run [s]
    until_s: float | None  # no run after this sim time [s]; None: to the end of the run
    line: int | None = None  # where it was written, for error messages


@dataclass(frozen=True)
class ScenarioOptions:
    traffic_rules: bool = True
    """Priority-based YIELD/PASS rules (paper Sect. 4.2); off: local obstacle handling only."""
    preempt: bool = True
    """A newly assigned task of strictly higher priority preempts the ongoing one."""
    seed: int = 0
    """0: the nominal scenario; any other seed jitters start poses and task release times."""
    max_sim_time_s: float = DEFAULT_MAX_SIM_TIME_S
    """The run stops (unfinished) when sim time reaches this [s]."""
    lidar_rays: str | int = "coarse"
    """'coarse' (about one ray per 5 degrees, for speed), 'full' (the real sensor), or a count."""
    max_wait_s: float = DEFAULT_MAX_WAIT_S
    """A task below priority 9 waiting this long to start goes ahead of the tasks below 9 [s]; 0: off."""
    custody_timeout_s: float = DEFAULT_CUSTODY_TIMEOUT_S
    """How long a robot waits at the station for a secure task's recipient before it takes the
    item back [s]; also how long a recipient waits for the robot."""


@dataclass(frozen=True)
class Scenario:
    name: str
    map: str
    base_dir: Path
    stations: tuple[Station, ...]
    robots: tuple[RobotSpec, ...]
    tasks: tuple[ScheduledTask, ...]
    options: ScenarioOptions = field(default_factory=ScenarioOptions)
    schedules: tuple[ScenarioSchedule, ...] = ()
    recipients: tuple[Recipient, ...] = ()
    source: str = "<scenario>"  # the file, for error messages
    field_lines: dict[str, int] = field(default_factory=dict, compare=False)
    """Source line of fields checked later against the map, e.g. "robots[1].start" -> 12."""

    def error(self, field_name: str, problem: str) -> ConfigError:
        """A one-line error about `field_name` of this scenario, with its line when known."""
        return ConfigError(problem, file=self.source, line=self.field_lines.get(field_name), field=field_name)

    def with_options(self, **changes: Any) -> Scenario:
        """This scenario with some `ScenarioOptions` fields replaced (`dataclasses.replace`)."""
        return replace(self, options=replace(self.options, **changes))


def bundled_scenario_names() -> list[str]:
    """Scenarios shipped in resources/scenarios (usable by name, e.g. `simulate paper`)."""
    return sorted(p.stem for p in Path(resources_scenarios.__file__).parent.glob("*.yaml"))


def find_scenario(spec: str | os.PathLike[str]) -> Path:
    """A scenario file path, or a bundled scenario's name (`paper`, `hospital`) -> its file."""
    path = Path(spec)
    if path.is_file():
        return path
    bundled = Path(resources_scenarios.__file__).parent / f"{path.name}.yaml"
    if path.suffix == "" and path.parent == Path(".") and bundled.is_file():
        return bundled
    names = ", ".join(bundled_scenario_names())
    raise ConfigError(f"no such scenario file (bundled scenarios: {names})", file=os.fspath(spec))


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate one scenario file (or bundled name); every error is a one-line ConfigError."""
    file = os.fspath(find_scenario(path))
    data = load_yaml(file)
    return parse_scenario(data, file=file, base_dir=Path(file).resolve().parent,
                          default_name=Path(file).stem)


def parse_scenario(data: Any, *, file: str, base_dir: Path, default_name: str = "scenario") -> Scenario:
    top = expect_mapping(data, file=file, field="scenario")
    reject_unknown_keys(top, TOP_LEVEL_KEYS, file)
    name = optional(top, "name", str, file) or default_name
    map_spec = require_str(top, "map", file)
    stations: tuple[Station, ...] = ()
    if top.get("stations") is not None:
        stations = tuple(parse_stations(expect_list(top["stations"], file=file, field="stations"), file).values())
    robots_data = require(top, "robots", list, file)
    if not robots_data:
        raise _error("must list at least one robot", file, "robots", top, "robots")
    robots = tuple(parse_robots(robots_data, file).values())
    options = _parse_options(top.get("options"), file)
    robot_names = {r.name for r in robots}
    tasks = tuple(_parse_tasks(_entries(top, "tasks", TASK_KEYS, file), file, robot_names,
                               options.max_sim_time_s))
    schedules = tuple(_parse_schedules(_entries(top, "schedules", SCHEDULE_KEYS, file), file, robot_names,
                                       options.max_sim_time_s))
    recipients = tuple(_parse_recipients(_entries(top, "recipients", RECIPIENT_KEYS, file), file,
                                         options.max_sim_time_s))
    return Scenario(name=name, map=map_spec, base_dir=base_dir, stations=stations, robots=robots,
                    tasks=tasks, options=options, source=file, field_lines=_field_lines(top),
                    schedules=schedules, recipients=recipients)


def _field_lines(top: Mapping[str, Any]) -> dict[str, int]:
    """Lines of the fields that are checked only once the map is loaded."""
    lines: dict[str, int] = {}
    if hasattr(top, "key_line"):
        lines["map"] = top.key_line("map")
    for section, keys in (("stations", ("id", "x", "y")), ("robots", ("name", "model", "start")),
                          ("tasks", ("goal",)), ("schedules", ("goal",)), ("recipients", ("station",))):
        items = top.get(section) or []
        for i, item in enumerate(items):
            for key in keys:
                if hasattr(item, "key_line"):
                    lines[f"{section}[{i}].{key}"] = item.key_line(key)
    return lines


def _error(problem: str, file: str, field_name: str, container: Any, key: Any = None) -> ConfigError:
    if key is None:
        return config_error(problem, file=file, field=field_name, container=container)
    return config_error(problem, file=file, field=field_name, container=container, key=key)


def _entries(top: Mapping[str, Any], section: str, keys: Sequence[str],
             file: str) -> list[tuple[str, Mapping[str, Any]]]:
    """The items of the list `section` (absent or null: none), each a mapping of only `keys`, with
    its field path ("tasks[2]"); at most MAX_SCENARIO_TASKS of them."""
    if top.get(section) is None:
        return []
    items = expect_list(top[section], file=file, field=section)
    if len(items) > MAX_SCENARIO_TASKS:
        raise _error(f"lists {len(items)} {section}; at most {MAX_SCENARIO_TASKS} are allowed",
                     file, section, top, section)
    out = []
    for i, item in enumerate(items):
        ctx = field_path(section, i)
        entry = expect_mapping(item, file=file, field=ctx,
                               line=items.item_line(i) if hasattr(items, "item_line") else None)
        reject_unknown_keys(entry, keys, file, ctx)
        out.append((ctx, entry))
    return out


def _goal_line(entry: Mapping[str, Any]) -> int | None:
    return entry.key_line("goal") if hasattr(entry, "key_line") else None


def _parse_tasks(entries: list[tuple[str, Mapping[str, Any]]], file: str, robot_names: set[str],
                 max_sim_time_s: float) -> list[ScheduledTask]:
    task_types = set(bundled_task_types())
    secure_types = bundled_secure_task_types()
    out = []
    for ctx, entry in entries:
        robot, goal, priority, task_type, wait = _task_fields(entry, file, ctx, robot_names, task_types)
        at = _start_time(entry, "at", file, ctx, max_sim_time_s)
        deadline = optional_number(entry, "deadline", file, ctx, minimum=0.0, exclusive_minimum=True,
                                   maximum=MAX_SIM_TIME_S)
        secure = _secure_flag(entry, file, ctx)
        pin = _pin(entry, file, ctx) if "pin" in entry else None
        is_secure = task_type in secure_types if secure is None else secure
        if is_secure and pin is None:
            why = f"task type {task_type!r} is secure" if secure is None else "the task is secure"
            raise _error(f"{why}: give the recipient PIN (pin: '<4 to 8 digits>')", file,
                         field_path(ctx, "pin"), entry)
        if pin is not None and not is_secure:
            raise _error("only a secure task takes a recipient PIN (secure: true)", file,
                         field_path(ctx, "pin"), entry, "pin")
        out.append(ScheduledTask(robot=robot, goal=goal, priority=priority, task_type=task_type,
                                 wait_time_s=wait, at_s=at, line=_goal_line(entry), deadline_s=deadline,
                                 secure=secure, pin=pin))
    return out


def _secure_flag(entry: Mapping[str, Any], file: str, ctx: str) -> bool | None:
    if "secure" in entry and not isinstance(entry["secure"], bool):
        raise _error(f"must be true or false, got {describe(entry['secure'])}", file,
                     field_path(ctx, "secure"), entry, "secure")
    value = entry.get("secure")
    return value if isinstance(value, bool) else None


def _pin(entry: Mapping[str, Any], file: str, ctx: str) -> str:
    """A recipient PIN: 4 to 8 digits in quotes (the message never repeats it)."""
    try:
        return check_pin(entry["pin"])
    except TaskRejected as exc:
        raise _error(exc.problem, file, field_path(ctx, "pin"), entry, "pin") from None


def _parse_recipients(entries: list[tuple[str, Mapping[str, Any]]], file: str,
                      max_sim_time_s: float) -> list[Recipient]:
    out = []
    for ctx, entry in entries:
        if "pin" not in entry:
            raise _error("is required: the PIN this recipient enters", file, field_path(ctx, "pin"), entry)
        out.append(Recipient(station=require_str(entry, "station", file, ctx),
                             at_s=_start_time(entry, "at", file, ctx, max_sim_time_s), pin=_pin(entry, file, ctx),
                             who=optional(entry, "who", str, file, ctx) or DEFAULT_RECIPIENT))
    return out


def _start_time(entry: Mapping[str, Any], key: str, file: str, ctx: str, max_sim_time_s: float) -> float:
    """A task's `at` or a schedule's `from_s`: 0 when absent, and before the run's end."""
    at = optional_number(entry, key, file, ctx, default=0.0, minimum=0.0)
    if at >= max_sim_time_s:
        raise _error(f"must be before options.max_sim_time ({max_sim_time_s:g} s), got {at:g}",
                     file, field_path(ctx, key), entry, key)
    return at


def _task_fields(entry: Mapping[str, Any], file: str, ctx: str, robot_names: set[str],
                 task_types: set[str]) -> tuple[str | None, str, int, str, float | None]:
    """The fields a task and a schedule share: robot (None: any), goal, priority, task_type, wait_time."""
    robot: str | None = require_str(entry, "robot", file, ctx)
    if robot == ANY_ROBOT:
        robot = None  # the robot that would finish it soonest when it is released (fsm.dispatch)
    elif robot not in robot_names:
        raise _error(f"unknown robot {robot!r} (robots: {', '.join(sorted(robot_names))}, "
                     f"or {ANY_ROBOT})", file, field_path(ctx, "robot"), entry, "robot")
    goal = require_str(entry, "goal", file, ctx)
    priority = require_int(entry, "priority", file, ctx, minimum=PRIORITY_MIN, maximum=PRIORITY_MAX)
    task_type = require_str(entry, "task_type", file, ctx)
    if task_type not in task_types:
        raise _error(f"unknown task type {task_type!r} (known: {', '.join(sorted(task_types))})",
                     file, field_path(ctx, "task_type"), entry, "task_type")
    wait = optional_number(entry, "wait_time", file, ctx, minimum=0.0, maximum=MAX_WAIT_TIME_S)
    return robot, goal, priority, task_type, wait


def _parse_schedules(entries: list[tuple[str, Mapping[str, Any]]], file: str, robot_names: set[str],
                     max_sim_time_s: float) -> list[ScenarioSchedule]:
    task_types = set(bundled_task_types())
    out = []
    for ctx, entry in entries:
        every = require_number(entry, "every_s", file, ctx, minimum=MIN_EVERY_S, maximum=MAX_SIM_TIME_S)
        robot, goal, priority, task_type, wait = _task_fields(entry, file, ctx, robot_names, task_types)
        if task_type in bundled_secure_task_types():
            raise _error(f"task type {task_type!r} is secure and cannot be scheduled: each run would need its "
                         "sender's recipient PIN", file, field_path(ctx, "task_type"), entry, "task_type")
        start = _start_time(entry, "from_s", file, ctx, max_sim_time_s)
        until = optional_number(entry, "until_s", file, ctx)
        if until is not None and until < start:
            raise _error(f"must not be before from_s ({start:g} s), got {until:g}",
                         file, field_path(ctx, "until_s"), entry, "until_s")
        if until is not None and until > max_sim_time_s:
            raise _error(f"must not exceed options.max_sim_time ({max_sim_time_s:g} s), got {until:g}",
                         file, field_path(ctx, "until_s"), entry, "until_s")
        out.append(ScenarioSchedule(robot=robot, goal=goal, priority=priority, task_type=task_type,
                                    wait_time_s=wait, every_s=every, from_s=start, until_s=until,
                                    line=_goal_line(entry)))
    return out


def _parse_options(data: Any, file: str) -> ScenarioOptions:
    if data is None:
        return ScenarioOptions()
    opts = expect_mapping(data, file=file, field="options")
    reject_unknown_keys(opts, OPTION_KEYS, file, "options")
    rays = opts.get("lidar_rays", "coarse")
    if isinstance(rays, bool) or not (rays in LIDAR_RAY_MODES
                                      or (isinstance(rays, int) and 1 <= rays <= MAX_LIDAR_RAYS)):
        raise _error(f"must be 'coarse', 'full' or a ray count from 1 to {MAX_LIDAR_RAYS}, "
                     f"got {describe(rays)}", file, "options.lidar_rays", opts, "lidar_rays")
    return ScenarioOptions(
        traffic_rules=_flag(opts, "traffic_rules", file),
        preempt=_flag(opts, "preempt", file),
        seed=optional_int(opts, "seed", file, "options", default=0, minimum=0, maximum=MAX_SEED),
        max_sim_time_s=optional_number(opts, "max_sim_time", file, "options",
                                       default=DEFAULT_MAX_SIM_TIME_S, exclusive_minimum=True, minimum=0.0,
                                       maximum=MAX_SIM_TIME_S),
        lidar_rays=rays,
        max_wait_s=optional_number(opts, "max_wait_s", file, "options", default=DEFAULT_MAX_WAIT_S, minimum=0.0,
                                   maximum=MAX_SIM_TIME_S),
        custody_timeout_s=optional_number(opts, "custody_timeout_s", file, "options",
                                          default=DEFAULT_CUSTODY_TIMEOUT_S, exclusive_minimum=True,
                                          minimum=0.0, maximum=MAX_SIM_TIME_S),
    )


def _flag(opts: Mapping[str, Any], key: str, file: str, default: bool = True) -> bool:
    """An on/off option: absent gives `default`; written, it must be true or false (not null)."""
    if key in opts and opts[key] is None:
        raise _error("must be true or false, got null", file, field_path("options", key), opts, key)
    return bool(optional(opts, key, bool, file, "options", default=default))

"""The catalogue of issue 11: every bad input and damaged or contended task database we tried,
as data. Each case builds its files in a fresh folder and says how to run the CLI on them and
which words the one-line error must contain (the field, or what is wrong with the file)."""

from __future__ import annotations

import contextlib
import sqlite3
import struct
import zlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from fsm.config.fleet_config import FleetConfig, RobotSpec, Station, load_stations
from fsm.task_manager import TaskManager
from fsm.task_store import TaskStore

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "resources" / "scenarios" / "paper.yaml"
HOSPITAL_STATIONS = REPO / "resources" / "maps" / "hospital" / "stations.yaml"


@dataclass
class Run:
    """One CLI invocation: its arguments, the database to compare byte for byte (if any), and a
    context held open while it runs (another program holding the database)."""

    argv: list[str]
    db: Path | None = None
    hold: Callable[[], contextlib.AbstractContextManager[Any]] | None = None


@dataclass(frozen=True)
class Case:
    id: str
    build: Callable[[Path], Run]
    expect: str  # in the one stderr line: the field, or what is wrong
    accepted: bool = False  # an accepted case exits 0 and keeps every row
    extra: dict[str, Any] = field(default_factory=dict)


# ------------------------------------------------------------------------------- scenario files
def paper() -> dict[str, Any]:
    return yaml.safe_load(PAPER.read_text(encoding="utf-8"))


def simulate(tmp: Path, scenario: Path | str, *more: str) -> list[str]:
    return ["simulate", str(scenario), "--out", str(tmp / "out"), "--quiet", *more]


def scenario_text(tmp: Path, text: str, name: str = "bad.yaml") -> Run:
    path = tmp / name
    path.write_text(text, encoding="utf-8")
    return Run(simulate(tmp, path))


def mutated(change: Callable[[dict[str, Any]], Any]) -> Callable[[Path], Run]:
    def build(tmp: Path) -> Run:
        data = paper()
        change(data)
        return scenario_text(tmp, yaml.safe_dump(data, sort_keys=False))
    return build


def raw(text: str | Callable[[], str]) -> Callable[[Path], Run]:
    return lambda tmp: scenario_text(tmp, text() if callable(text) else text)


def alias_bomb(indent: str = "    ") -> str:
    """Nine levels of nine aliases: 9^9 (387 M) strings, in 400 bytes."""
    lines = [f'{indent}a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 9):
        prev, name = chr(ord("a") + i - 1), chr(ord("a") + i)
        lines.append(f"{indent}{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


PAPER_HEAD = ("map: hospital\nrobots:\n  - {name: tiago_1, model: tiago_base, start: pharmacy}\n")


def big_file(tmp: Path) -> Run:
    path = tmp / "big.yaml"
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(PAPER_HEAD + "# padding\n")
        handle.write(("#" * 99 + "\n") * 500_000)  # 50 MB
    return Run(simulate(tmp, path))


def big_task_list(tmp: Path) -> Run:
    line = "  - {robot: tiago_1, goal: ward_a, priority: 5, task_type: delivery, wait_time: 3.0, at: 0.0}\n"
    path = tmp / "tasks.yaml"
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(PAPER_HEAD + "tasks:\n")
        handle.write(line * (50_000_000 // len(line)))
    return Run(simulate(tmp, path))


# ------------------------------------------------------------------------------- map files
def ros_map(tmp: Path, meta: str, image: bytes | None = None, image_name: str = "m.pgm",
            robot_at: tuple[float, float] = (1.0, 1.0)) -> Run:
    if image is not None:
        (tmp / image_name).write_bytes(image)
    (tmp / "m.yaml").write_text(meta, encoding="utf-8")
    scenario = {"map": "m.yaml", "robots": [{"name": "r", "model": "tiago_base",
                                             "start": {"x": robot_at[0], "y": robot_at[1]}}]}
    return scenario_text(tmp, yaml.safe_dump(scenario))


def map_meta(image: str = "m.pgm", origin: str = "[0.0, 0.0, 0.0]") -> str:
    return (f"image: {image}\nresolution: 0.05\norigin: {origin}\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")


def free_pgm(width: int, height: int) -> bytes:
    return f"P5\n{width} {height}\n255\n".encode() + b"\xfe" * (width * height)


def sparse_pgm(path: Path, width: int, height: int) -> None:
    """A full-size PGM of width x height free pixels, written as a sparse file (no disk used)."""
    header = f"P5\n{width} {height}\n255\n".encode()
    with open(path, "wb") as handle:
        handle.write(header)
        handle.truncate(len(header) + width * height)


def png_header_only(width: int, height: int) -> bytes:
    """A PNG that claims width x height pixels (one row of data): a decompression bomb's header."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    header = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(b"\x00" + b"\xff" * 1000)) + chunk(b"IEND", b""))


# ------------------------------------------------------------------------------- task databases
def fleet_config(extra_stations: tuple[str, ...] = ()) -> FleetConfig:
    stations = dict(load_stations(HOSPITAL_STATIONS))
    for name in extra_stations:
        stations[name] = Station(name, 0.0, 0.0, None, name.title())
    robots = {r["name"]: RobotSpec(r["name"], r["model"], r["start"]) for r in paper()["robots"]}
    return FleetConfig(stations, robots, ("delivery", "medication", "pickup"))


def make_db(path: Path, *, kitchen: bool = False) -> Path:
    """A task store with a completed, a cancelled and (with `kitchen`) a pending task for a
    station the bundled hospital does not have. No task is left to run, so a run ends at once."""
    with TaskManager(fleet_config(("kitchen",)), TaskStore(path), clock=lambda: 1.0,
                     operator="catalogue") as manager:
        done = manager.assign("tiago_1", "pharmacy", 5, "delivery")
        manager.notify_started(done.id)
        manager.notify_executed(done.id)
        manager.cancel(manager.assign("tiago_2", "ward_a", 3, "pickup").id)
        if kitchen:
            manager.assign("ridgeback_1", "kitchen", 7, "medication", wait_time=2.0)
    return path


def db_sql(*statements: str, command: str = "simulate") -> Callable[[Path], Run]:
    """A good store damaged by `statements` (run with the sqlite3 module, as a user would)."""
    def build(tmp: Path) -> Run:
        db = make_db(tmp / "tasks.db")
        conn = sqlite3.connect(db, isolation_level=None)
        for statement in statements:
            conn.execute(statement)
        conn.close()
        return db_run(tmp, db, command)
    return build


def db_run(tmp: Path, db: Path, command: str = "simulate") -> Run:
    if command == "console":
        return Run(["console", str(PAPER), "--db", str(db), "--smoke-test"], db=db)
    return Run(simulate(tmp, PAPER, "--db", str(db)), db=db)


def db_read_only_file(command: str) -> Callable[[Path], Run]:
    def build(tmp: Path) -> Run:
        db = make_db(tmp / "tasks.db")
        db.chmod(0o444)
        return db_run(tmp, db, command)
    return build


def db_read_only_folder(tmp: Path) -> Run:
    folder = tmp / "ro"
    folder.mkdir()
    db = make_db(folder / "tasks.db")
    (folder / "tasks.db.lock").unlink()
    folder.chmod(0o555)
    return db_run(tmp, db)


def db_held_by_hospital_fleet(command: str) -> Callable[[Path], Run]:
    def build(tmp: Path) -> Run:
        db = make_db(tmp / "tasks.db")
        return Run(db_run(tmp, db, command).argv, db=db, hold=lambda: TaskStore(db))
    return build


@contextlib.contextmanager
def sqlite_exclusive(db: Path) -> Iterator[None]:
    conn = sqlite3.connect(db, isolation_level=None)
    conn.execute("PRAGMA locking_mode = EXCLUSIVE")
    conn.execute("BEGIN EXCLUSIVE")
    try:
        yield
    finally:
        conn.execute("ROLLBACK")
        conn.close()


def db_exclusive_lock(tmp: Path) -> Run:
    db = make_db(tmp / "tasks.db")
    return Run(db_run(tmp, db).argv, db=db, hold=lambda: sqlite_exclusive(db))


def db_text_file(tmp: Path) -> Run:
    db = tmp / "tasks.db"
    db.write_text("not a database at all\n" * 100)
    return db_run(tmp, db)


def db_foreign(tmp: Path) -> Run:
    db = tmp / "tasks.db"
    conn = sqlite3.connect(db)
    conn.execute("CREATE TABLE customers (id INTEGER)")
    conn.commit()
    conn.close()
    return db_run(tmp, db)


def db_kitchen(tmp: Path) -> Run:
    return db_run(tmp, make_db(tmp / "tasks.db", kitchen=True))


# ------------------------------------------------------------------------------- the table
def _task0(**changes: Any) -> Callable[[dict[str, Any]], Any]:
    return lambda d: d["tasks"][0].update(changes)


def _options(**changes: Any) -> Callable[[dict[str, Any]], Any]:
    return lambda d: d["options"].update(changes)


CASES: list[Case] = [
    # scenario files: counts, sizes, aliases, nesting
    Case("lidar_rays_huge", mutated(_options(lidar_rays=100_000_000)), "options.lidar_rays"),
    Case("lidar_rays_zero", mutated(_options(lidar_rays=0)), "options.lidar_rays"),
    Case("alias_bomb_lidar_rays", raw(PAPER_HEAD + "options:\n  lidar_rays:\n" + alias_bomb()),
         "options.lidar_rays"),
    Case("recursive_alias", raw(PAPER_HEAD + "options: &o {lidar_rays: *o}\n"), "recursive alias"),
    Case("nested_flow_50000", raw(PAPER_HEAD + "tasks: " + "[" * 50_000 + "\n"), "tasks"),
    Case("nested_block_3000", raw(lambda: PAPER_HEAD + "options:\n" + "".join(
        " " * (i + 2) + f"k{i}:\n" for i in range(3000))), "larger than 512 KiB"),  # 4.5 MB of indent
    Case("nested_block_200", raw(lambda: PAPER_HEAD + "options:\n" + "".join(
        " " * (i + 2) + f"k{i}:\n" for i in range(200))), "options.k0.k1...: invalid YAML: nested deeper"),
    Case("file_50_mb", big_file, "larger than 512 KiB"),
    Case("task_list_50_mb", big_task_list, "larger than 512 KiB"),
    Case("nul_byte", raw(PAPER_HEAD + "name: a\x00b\n"), "bad.yaml:4: invalid YAML: unacceptable character #x0000"),
    Case("integer_over_4300_digits", raw(PAPER_HEAD + "options: {seed: " + "9" * 5000 + "}\n"),
         "invalid YAML value"),
    Case("not_utf8", lambda tmp: (tmp.joinpath("bad.yaml").write_bytes(b"map: \xff\xfe\n"),
                                  Run(simulate(tmp, tmp / "bad.yaml")))[1], "not UTF-8"),
    Case("robot_model_alias_bomb", lambda tmp: (tmp.joinpath("bomb.yaml").write_text(
        "name: bomb\nlidar:\n" + alias_bomb("  ")), mutated(lambda d: d["robots"][0].update(
            model=str(tmp / "bomb.yaml")))(tmp))[1], "robots[0].model"),
    Case("robot_model_50_mb", lambda tmp: (tmp.joinpath("big.yaml").write_text("#" * 50_000_000),
                                           mutated(lambda d: d["robots"][0].update(
                                               model=str(tmp / "big.yaml")))(tmp))[1], "robots[0].model"),
    Case("station_id_integer", mutated(lambda d: d.update(stations=[{"id": 5, "x": 5.2, "y": 15.0}])),
         "stations[0].id"),
    Case("robot_name_integer", mutated(lambda d: d["robots"][0].update(name=7)), "robots[0].name"),
    Case("preempt_null", mutated(_options(preempt=None)), "options.preempt"),
    Case("traffic_rules_null", mutated(_options(traffic_rules=None)), "options.traffic_rules"),
    Case("wait_time_1e308", mutated(_task0(wait_time=1.0e308)), "tasks[0].wait_time"),
    Case("wait_time_over_a_day", mutated(_task0(wait_time=86_401.0)), "tasks[0].wait_time"),
    Case("at_1e308", mutated(_task0(at=1.0e308)), "tasks[0].at"),
    Case("at_after_max_sim_time", mutated(_task0(at=600.0)), "tasks[0].at"),
    Case("max_sim_time_1e308", mutated(_options(max_sim_time=1.0e308)), "options.max_sim_time"),
    Case("too_many_tasks", mutated(lambda d: d.update(tasks=d["tasks"][:1] * 10_001)), "tasks"),
    Case("seed_negative", mutated(_options(seed=-1)), "options.seed"),
    # these held before; kept so they keep holding
    Case("unknown_top_field", mutated(lambda d: d.update(colour="blue")), "colour: unknown field"),
    Case("unknown_option", mutated(_options(speed=3)), "options.speed: unknown field"),
    Case("priority_12", mutated(_task0(priority=12)), "tasks[0].priority"),
    Case("priority_text", mutated(_task0(priority="high")), "tasks[0].priority"),
    Case("wait_time_negative", mutated(_task0(wait_time=-3)), "tasks[0].wait_time"),
    Case("wait_time_nan", raw(PAPER_HEAD + "tasks:\n  - {robot: tiago_1, goal: lab, priority: 5, "
                                           "task_type: delivery, wait_time: .nan}\n"), "tasks[0].wait_time"),
    Case("unknown_goal", mutated(_task0(goal="nowhere")), "tasks[0].goal"),
    Case("unknown_robot_in_task", mutated(_task0(robot="r2d2")), "tasks[0].robot"),
    Case("unknown_task_type", mutated(_task0(task_type="pizza")), "tasks[0].task_type"),
    Case("unknown_model", mutated(lambda d: d["robots"][0].update(model="hoverbot")), "robots[0].model"),
    Case("start_in_a_wall", mutated(lambda d: d["robots"][0].update(start={"x": 12.0, "y": 14.0})),
         "robots[0].start"),
    Case("start_off_the_map", mutated(lambda d: d["robots"][0].update(start={"x": 500.0, "y": 14.0})),
         "robots[0].start"),
    Case("start_overlapping", mutated(lambda d: d["robots"][1].update(start="pharmacy")), "robots[1].start"),
    Case("duplicate_robot", mutated(lambda d: d["robots"].append(dict(d["robots"][0]))), "robots[3].name"),
    Case("duplicate_key", raw(PAPER_HEAD + "map: hospital\n"), "duplicate key 'map'"),
    Case("no_robots", mutated(lambda d: d.update(robots=[])), "robots"),
    Case("map_missing", mutated(lambda d: d.update(map="missing/map.yaml")), "map"),
    Case("yaml_syntax", raw(PAPER_HEAD + "tasks: [unclosed\n"), "invalid YAML"),
    Case("empty_file", raw(""), "scenario"),
    Case("a_list_not_a_mapping", raw("- 1\n- 2\n"), "scenario"),
    Case("no_such_file", lambda tmp: Run(simulate(tmp, tmp / "absent.yaml")), "no such scenario file"),
    Case("out_is_a_file", lambda tmp: (tmp.joinpath("f").write_text("x"),
                                       Run(["simulate", str(PAPER), "--out", str(tmp / "f")]))[1], "--out"),
    # command lines
    Case("seed_abc", lambda tmp: Run(simulate(tmp, PAPER, "--seed", "abc")), "--seed"),
    Case("max_sim_time_minus_inf", lambda tmp: Run(simulate(tmp, PAPER, "--max-sim-time", "-inf")),
         "--max-sim-time"),
    Case("max_sim_time_inf", lambda tmp: Run(simulate(tmp, PAPER, "--max-sim-time", "inf")),
         "--max-sim-time"),
    Case("max_sim_time_nan", lambda tmp: Run(simulate(tmp, PAPER, "--max-sim-time", "nan")),
         "--max-sim-time"),
    Case("unknown_option_flag", lambda tmp: Run(simulate(tmp, PAPER, "--bogus")), "--bogus"),
    Case("experiment_seeds_huge", lambda tmp: Run(["experiment", str(PAPER), "--out", str(tmp / "out"),
                                                    "--seeds", "1000000000"]), "--seeds"),
    Case("experiment_jobs_huge", lambda tmp: Run(["experiment", str(PAPER), "--out", str(tmp / "out"),
                                                  "--jobs", "100000"]), "--jobs"),
    Case("experiment_max_sim_time_inf", lambda tmp: Run(["experiment", str(PAPER), "--out", str(tmp / "out"),
                                                         "--max-sim-time", "inf"]), "--max-sim-time"),
    Case("experiment_lidar_rays", lambda tmp: (mutated(_options(lidar_rays=100_000_000))(tmp),
                                               Run(["experiment", str(tmp / "bad.yaml"), "--out",
                                                    str(tmp / "out"), "--quick", "--quiet"]))[1],
         "options.lidar_rays"),
    Case("console_lidar_rays", lambda tmp: (mutated(_options(lidar_rays=100_000_000))(tmp),
                                            Run(["console", str(tmp / "bad.yaml"), "--db", str(tmp / "c.db"),
                                                 "--smoke-test"]))[1], "options.lidar_rays"),
    # map files
    Case("map_origin_alias_bomb", lambda tmp: ros_map(tmp, map_meta(origin="\n" + alias_bomb("  ")),
                                                      free_pgm(40, 40)), "origin"),
    Case("map_image_alias_bomb", lambda tmp: ros_map(tmp, map_meta(image="\n" + alias_bomb("  ")),
                                                     free_pgm(40, 40)), "image"),
    Case("map_origin_long_list", lambda tmp: ros_map(tmp, map_meta(origin="[" + ", ".join(["1"] * 10_000) + "]"),
                                                     free_pgm(40, 40)), "origin"),
    Case("map_png_20000_squared", lambda tmp: ros_map(tmp, map_meta("m.png"), png_header_only(20_000, 20_000),
                                                      "m.png"), "image"),
    Case("map_pgm_20000_squared", lambda tmp: ros_map(tmp, map_meta(), b"P5\n20000 20000\n255\n" + b"\xfe" * 4096),
         "image"),
    Case("map_pgm_20000_squared_full", lambda tmp: ros_map(tmp, map_meta(), sparse_pgm(tmp / "m.pgm", 20_000, 20_000)),
         "image"),
    Case("map_1x1_with_a_robot", lambda tmp: ros_map(tmp, map_meta(), free_pgm(1, 1), robot_at=(0.025, 0.025)),
         "robots[0].start"),
    Case("map_resolution_zero", lambda tmp: ros_map(tmp, map_meta().replace("0.05", "0"), free_pgm(40, 40)),
         "resolution"),
    Case("map_image_missing", lambda tmp: ros_map(tmp, map_meta("absent.pgm")), "image"),
    Case("map_image_garbage", lambda tmp: ros_map(tmp, map_meta("m.png"), b"not a png", "m.png"), "image"),
    # task databases: damaged
    Case("db_column_dropped", db_sql("ALTER TABLE tasks DROP COLUMN reason"), "tasks: damaged task store"),
    Case("db_column_renamed", db_sql("ALTER TABLE tasks RENAME COLUMN priority TO prio"),
         "tasks: damaged task store: table tasks lacks column(s) priority"),
    Case("db_next_task_id_deleted", db_sql("DELETE FROM meta WHERE key = 'next_task_id'"), "meta.next_task_id"),
    Case("db_next_task_id_text", db_sql("UPDATE meta SET value = 'many' WHERE key = 'next_task_id'"),
         "meta.next_task_id"),
    Case("db_state_json_corrupt", db_sql("INSERT INTO meta VALUES ('state.paused_robots', '[\"tiago_1\"')"),
         "meta.state.paused_robots"),
    Case("db_state_json_wrong_type", db_sql("INSERT INTO meta VALUES ('state.paused_robots', '7')"),
         "meta.state.paused_robots"),
    Case("db_priority_99", db_sql("UPDATE tasks SET priority = 99 WHERE id = 1"), "tasks[id=1].priority"),
    Case("db_priority_text", db_sql("UPDATE tasks SET priority = 'high' WHERE id = 1"), "tasks[id=1].priority"),
    Case("db_wait_time_huge", db_sql("UPDATE tasks SET wait_time = 1e308 WHERE id = 1"), "tasks[id=1].wait_time"),
    Case("db_goal_empty", db_sql("UPDATE tasks SET goal_id = '' WHERE id = 2"), "tasks[id=2].goal_id"),
    Case("db_time_text", db_sql("UPDATE tasks SET finished_at = 'yesterday' WHERE id = 1"),
         "tasks[id=1].finished_at"),
    Case("db_audit_dropped", db_sql("DROP TABLE audit"), "not a hospital-fleet task store"),
    Case("db_schema_newer", db_sql("UPDATE meta SET value = '99' WHERE key = 'schema_version'"), "newer"),
    Case("db_schema_marker_gone", db_sql("DELETE FROM meta WHERE key = 'schema'"), "no schema marker"),
    Case("db_text_file", db_text_file, "--db: not a hospital-fleet task store"),
    Case("db_foreign_sqlite", db_foreign, "not a hospital-fleet task store"),
    Case("db_is_a_directory", lambda tmp: (tmp.joinpath("d.db").mkdir(),
                                           Run(simulate(tmp, PAPER, "--db", str(tmp / "d.db"))))[1],
         "is a directory"),
    Case("db_console_column_dropped", db_sql("ALTER TABLE tasks DROP COLUMN reason", command="console"),
         "tasks: damaged task store"),
    # task databases: contended or not writable
    Case("db_read_only_file", db_read_only_file("simulate"), "--db: the task database is read-only"),
    Case("db_console_read_only_file", db_read_only_file("console"), "--db: the task database is read-only"),
    Case("db_read_only_folder", db_read_only_folder, "--db: the database's folder"),
    Case("db_exclusive_sqlite_lock", db_exclusive_lock, "--db: locked by another program"),
    Case("db_second_simulate", db_held_by_hospital_fleet("simulate"), "--db: in use by another hospital-fleet (pid "),
    Case("db_second_console", db_held_by_hospital_fleet("console"), "--db: in use by another hospital-fleet (pid "),
    # accepted: a stored task for a station this map lacks is kept, and failed with the reason
    Case("db_station_not_on_map", db_kitchen, "", accepted=True,
         extra={"failed": {3: "station 'kitchen' is not on this map"}}),
]

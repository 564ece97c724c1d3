"""Line-aware YAML loading and the field-check helpers validators build on."""

from __future__ import annotations

import pytest

from fsm.config.errors import ConfigError, field_path
from fsm.config.yaml_fields import (
    describe,
    optional,
    optional_int,
    optional_number,
    optional_str,
    reject_unknown_keys,
    require,
    require_int,
    require_number,
    require_str,
)
from fsm.config.yaml_source import YamlList, YamlMap, load_yaml, parse_yaml

DOC = """\
name: ward
stations:
  - id: a
    x: 1.5
  - id: b
    x: 2
flags: [true, false]
"""


def test_containers_remember_their_lines() -> None:
    data = parse_yaml(DOC, "doc.yaml")
    assert isinstance(data, YamlMap) and data.line == 1
    assert data == {"name": "ward", "stations": [{"id": "a", "x": 1.5}, {"id": "b", "x": 2}],
                    "flags": [True, False]}
    assert data.key_line("stations") == 2
    assert data.key_line("flags") == 7
    stations = data["stations"]
    assert isinstance(stations, YamlList) and stations.line == 3
    assert [stations.item_line(i) for i in range(2)] == [3, 5]
    assert stations[1].line == 5 and stations[1].key_line("x") == 6
    assert data["flags"].item_line(1) == 7


def test_unknown_key_or_index_falls_back_to_container_line() -> None:
    data = parse_yaml(DOC, "doc.yaml")
    assert data.key_line("nope") == 1
    assert data["stations"].item_line(99) == 3


def test_safe_semantics_and_merge_keys() -> None:
    data = parse_yaml("base: &b {p: 1, q: 2}\nm:\n  <<: *b\n  q: 3\n", "m.yaml")
    assert data["m"] == {"p": 1, "q": 3}
    assert data["m"].key_line("q") == 4
    with pytest.raises(ConfigError, match=r"m\.yaml:1: invalid YAML"):
        parse_yaml("!!python/object:os.system {}\n", "m.yaml")


def test_plain_dict_equality_and_empty_document() -> None:
    assert parse_yaml("", "e.yaml") is None
    assert parse_yaml("[]", "e.yaml") == []
    assert YamlMap(a=1).key_line("a") == 0  # not from a file


@pytest.mark.parametrize(("text", "line", "problem"), [
    ("a: 1\na: 2\n", 2, "duplicate key 'a' (first on line 1)"),
    ("a: [1, 2\nb: 3\n", 2, "invalid YAML"),
    ("a: b: c\n", 1, "mapping values are not allowed"),
    ("x:\n  - 1\n - 2\n", 3, "invalid YAML"),
])
def test_syntax_errors_name_file_and_line(text: str, line: int, problem: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_yaml(text, "bad.yaml")
    assert info.value.file == "bad.yaml" and info.value.line == line
    assert problem in str(info.value)
    assert str(info.value).startswith(f"bad.yaml:{line}: ")
    assert "\n" not in str(info.value)


def test_load_yaml_reads_files_and_reports_missing_ones(tmp_path) -> None:
    good = tmp_path / "good.yaml"
    good.write_text("k: [1, 2]\n", encoding="utf-8")
    assert load_yaml(good)["k"].item_line(1) == 1
    missing = tmp_path / "missing.yaml"
    with pytest.raises(ConfigError, match=r"missing\.yaml: file not found"):
        load_yaml(missing)
    with pytest.raises(ConfigError, match="is a directory"):
        load_yaml(tmp_path)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ConfigError, match=r"bin\.yaml: not UTF-8"):
        load_yaml(binary)
    broken = tmp_path / "broken.yaml"
    broken.write_text("a: 1\nb: [\n", encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_yaml(broken)
    assert info.value.file == str(broken) and info.value.line == 3


def test_field_path_and_describe() -> None:
    assert field_path("stations", 2) == "stations[2]"
    assert field_path("stations[2]", "x") == "stations[2].x"
    assert field_path("", "name") == "name"
    assert [describe(v) for v in ("abc", True, None, [1], {}, 1.5, "")] == \
        ["'abc'", "true", "null", "a list", "a mapping", "1.5", "an empty string"]


ITEM = parse_yaml("""\
s: hello
blank: "  "
n: 3
f: 2.5
b: true
q: "4"
nan: .nan
inf: .inf
neg: -1
""", "item.yaml")


@pytest.mark.parametrize(("check", "field", "line", "problem"), [
    (lambda: require(ITEM, "missing", str, "item.yaml", "robots[0]"), "robots[0].missing", 1,
     "missing required field"),
    (lambda: require(ITEM, "n", str, "item.yaml", "x"), "x.n", 3, "must be a string, got 3"),
    (lambda: require_str(ITEM, "blank", "item.yaml"), "blank", 2, "must not be empty"),
    (lambda: require_number(ITEM, "b", "item.yaml"), "b", 5, "must be a number, got true"),
    (lambda: require_number(ITEM, "q", "item.yaml"), "q", 6, "must be a number, got '4'"),
    (lambda: require_number(ITEM, "nan", "item.yaml"), "nan", 7, "must be a finite number"),
    (lambda: require_number(ITEM, "inf", "item.yaml"), "inf", 8, "must be a finite number"),
    (lambda: require_number(ITEM, "neg", "item.yaml", minimum=0), "neg", 9, "must be at least 0"),
    (lambda: require_number(ITEM, "n", "item.yaml", maximum=2), "n", 3, "must be at most 2"),
    (lambda: require_number(ITEM, "neg", "item.yaml", minimum=0, exclusive_minimum=True), "neg",
     9, "must be greater than 0"),
    (lambda: require_int(ITEM, "f", "item.yaml"), "f", 4, "must be an integer, got 2.5"),
    (lambda: require_int(ITEM, "b", "item.yaml"), "b", 5, "must be an integer, got true"),
    (lambda: optional_number(ITEM, "s", "item.yaml"), "s", 1, "must be a number, got 'hello'"),
    (lambda: optional_int(ITEM, "n", "item.yaml", minimum=5), "n", 3, "must be at least 5"),
    (lambda: optional(ITEM, "n", (str, list), "item.yaml"), "n", 3, "must be a string or a list"),
    (lambda: reject_unknown_keys(ITEM, ("s", "n"), "item.yaml", "top"), "top.blank", 2,
     "unknown field (allowed: n, s)"),
])
def test_field_checks_name_file_line_field_problem(check, field, line, problem) -> None:
    with pytest.raises(ConfigError) as info:
        check()
    err = info.value
    assert (err.file, err.line, err.field) == ("item.yaml", line, field)
    assert problem in err.problem
    assert str(err) == f"item.yaml:{line}: {field}: {err.problem}"


def test_field_checks_return_values() -> None:
    assert require_number(ITEM, "n", "item.yaml") == 3.0
    assert isinstance(require_number(ITEM, "n", "item.yaml"), float)
    assert require_int(ITEM, "n", "item.yaml", minimum=0, maximum=9) == 3
    assert require_str(ITEM, "s", "item.yaml") == "hello"
    assert optional_number(ITEM, "absent", "item.yaml", default=1.0) == 1.0
    assert optional_str(ITEM, "absent", "item.yaml", default="d") == "d"
    assert optional_int(ITEM, "absent", "item.yaml") is None
    assert require(ITEM, "b", bool, "item.yaml") is True
    reject_unknown_keys({"a": 1}, ["a", "b"], "x.yaml")


# ---------------------------------------------------------------------------------- limits

def _alias_bomb(levels: int = 9) -> str:
    lines = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels):
        prev, name = chr(ord("a") + i - 1), chr(ord("a") + i)
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(("text", "message"), [
    ("options:\n  rays:\n" + "".join("    " + line + "\n" for line in _alias_bomb().splitlines()),
     "doc.yaml:8: options.rays.f...: invalid YAML: document expands to more than 200000 values"),
    ("x: " + "[" * 5000, "doc.yaml:1: x[0][0]...: invalid YAML: nested deeper than 64 levels"),
    ("x: &a [1, *a]\n", "doc.yaml:1: x[1]: invalid YAML: recursive alias"),
    ("a: 1\nb: x\x00y\n", "doc.yaml:2: invalid YAML: unacceptable character #x0000"),
    ("a: " + "7" * 5000 + "\n", "doc.yaml: invalid YAML value: Exceeds the limit (4300 digits)"),
])
def test_documents_past_a_limit_are_refused_in_one_line(text, message) -> None:
    with pytest.raises(ConfigError) as info:
        parse_yaml(text, "doc.yaml")
    assert str(info.value).startswith(message), str(info.value)
    assert "\n" not in str(info.value) and len(str(info.value)) <= 400


def test_aliases_within_the_limit_still_work() -> None:
    data = parse_yaml(_alias_bomb(levels=4), "doc.yaml")  # 9^4 = 6,561 values
    assert len(data["d"]) == 9 and data["d"][0][0][0] == ["lol"] * 9


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path) -> None:
    from fsm.config.limits import MAX_YAML_FILE_BYTES

    path = tmp_path / "big.yaml"
    with open(path, "wb") as handle:
        handle.truncate(MAX_YAML_FILE_BYTES + 1)  # sparse: nothing to read in time
    with pytest.raises(ConfigError, match="file is larger than 512 KiB"):
        load_yaml(path)


def test_describe_cuts_a_long_value_to_60_characters() -> None:
    text = describe("x" * 10_000)
    assert len(text) == 60 and text.endswith("...")

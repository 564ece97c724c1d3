"""YAML that remembers where things came from, and the checks validators build on.

`load_yaml(path)` has `yaml.safe_load` semantics (only plain data: mappings, lists, strings,
numbers, booleans, null, dates), except that every mapping is a `YamlMap` and every sequence a
`YamlList`, both plain `dict`/`list` subclasses that know their 1-based source line and the line of
each key or item. More differences: a key repeated within one mapping is an error (safe_load
keeps the last one silently); a file over `MAX_YAML_FILE_BYTES`, a document nested deeper than
`MAX_YAML_DEPTH` or of more than `MAX_YAML_NODES` nodes (an alias counts as the nodes it stands
for, so an "alias bomb" is refused while it is composed) and a recursive alias are errors; and
every failure is a `ConfigError` naming the file and line.

The helpers below (`require`, `optional`, `require_number`, `reject_unknown_keys`, ...) check one
field of a loaded mapping and raise a `ConfigError` whose message is one line:
``stations.yaml:7: stations[2].x: must be a number, got 'abc'``. Field paths are built with
`field_path`: ``field_path("stations", 2) == "stations[2]"``, ``field_path("stations[2]", "x")
== "stations[2].x"``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from typing import Any, overload

import yaml

from fsm.config.errors import ConfigError, clip
from fsm.config.limits import MAX_YAML_DEPTH, MAX_YAML_FILE_BYTES, MAX_YAML_NODES

__all__ = [
    "YamlMap",
    "YamlList",
    "load_yaml",
    "parse_yaml",
    "field_path",
    "describe",
    "line_of",
    "config_error",
    "expect_mapping",
    "expect_list",
    "require",
    "optional",
    "require_str",
    "optional_str",
    "require_number",
    "optional_number",
    "require_int",
    "optional_int",
    "reject_unknown_keys",
]

_MISSING = object()


class YamlMap(dict[Any, Any]):
    """A mapping loaded from YAML. `line` is the 1-based line where it starts (0: not from a file)."""

    line: int = 0
    _key_lines: dict[Any, int]  # set by the loader; absent on a YamlMap built by hand

    def key_line(self, key: Any) -> int:
        """1-based line of `key` in the source; the mapping's own line if unknown."""
        lines: dict[Any, int] = getattr(self, "_key_lines", {})
        return lines.get(key, self.line)


class YamlList(list[Any]):
    """A sequence loaded from YAML. `line` is the 1-based line where it starts (0: not from a file)."""

    line: int = 0
    _item_lines: list[int]  # set by the loader; absent on a YamlList built by hand

    def item_line(self, index: int) -> int:
        """1-based line of item `index` in the source; the list's own line if unknown."""
        lines: list[int] = getattr(self, "_item_lines", [])
        if -len(lines) <= index < len(lines):
            return lines[index]
        return self.line


class _LineLoader(yaml.SafeLoader):
    """SafeLoader whose mappings and sequences are `YamlMap`/`YamlList` carrying source lines,
    and whose composer refuses documents that are too deep or expand to too many nodes."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._nodes = 0  # nodes composed so far, an alias counted as its whole expansion
        self._path: list[str | int] = []  # where the composer is, to name the field in errors

    def _refuse(self, problem: str, mark: yaml.Mark) -> _LimitError:
        shown = self._path[:4]
        field = ""
        for key in shown:
            field = field_path(field, key if isinstance(key, int) else clip(str(key), 30))
        return _LimitError(problem, mark, field + ("..." if len(self._path) > len(shown) else ""))

    def _count(self, nodes: int, mark: yaml.Mark) -> None:
        self._nodes += nodes
        if self._nodes > MAX_YAML_NODES:
            raise self._refuse(f"document expands to more than {MAX_YAML_NODES} values "
                               "(aliases count as everything they repeat)", mark)

    def compose_node(self, parent: yaml.Node | None, index: Any) -> Any:
        mark = self.peek_event().start_mark  # type: ignore[no-untyped-call]
        if isinstance(index, yaml.ScalarNode):  # a mapping value: index is its key's node
            self._path.append(index.value)
        elif isinstance(index, int):  # a sequence item
            self._path.append(index)
        else:  # a key, or the document itself
            self._path.append("")
        try:
            return self._compose_counted(parent, index, mark)
        finally:
            self._path.pop()

    def _compose_counted(self, parent: yaml.Node | None, index: Any, mark: yaml.Mark) -> Any:
        node: Any
        if self.check_event(yaml.AliasEvent):
            node = super().compose_node(parent, index)
            size = getattr(node, "_expanded_size", None)
            if size is None:
                raise self._refuse("recursive alias (it refers to a value that contains it)", mark)
            self._count(size, mark)
            return node
        self._depth += 1
        if self._depth > MAX_YAML_DEPTH:
            raise self._refuse(f"nested deeper than {MAX_YAML_DEPTH} levels", mark)
        before = self._nodes
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        self._count(1, mark)
        node._expanded_size = self._nodes - before
        return node


class _LimitError(yaml.composer.ComposerError):
    """A document over one of the limits; `field` is where (``options.lidar_rays``)."""

    def __init__(self, problem: str, mark: yaml.Mark, field: str) -> None:
        super().__init__(None, None, problem, mark)
        self.field = field


def _construct_map(loader: _LineLoader, node: yaml.MappingNode) -> Iterator[YamlMap]:
    data = YamlMap()
    data.line = node.start_mark.line + 1
    yield data
    seen: dict[Any, int] = {}
    for key_node, _value_node in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=False)
        try:
            first = seen.get(key)
        except TypeError:
            continue  # unhashable: construct_mapping reports it with its line
        line = key_node.start_mark.line + 1
        if first is not None:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first on line {first})", key_node.start_mark)
        seen[key] = line
    data.update(loader.construct_mapping(node))  # flattens '<<' merges into node.value
    data._key_lines = {}
    for key_node, _value_node in node.value:
        key = loader.construct_object(key_node, deep=False)
        data._key_lines[key] = key_node.start_mark.line + 1  # later pairs win, as values do


def _construct_seq(loader: _LineLoader, node: yaml.SequenceNode) -> Iterator[YamlList]:
    data = YamlList()
    data.line = node.start_mark.line + 1
    data._item_lines = [item.start_mark.line + 1 for item in node.value]
    yield data
    data.extend(loader.construct_sequence(node))


_LineLoader.add_constructor("tag:yaml.org,2002:map", _construct_map)
_LineLoader.add_constructor("tag:yaml.org,2002:seq", _construct_seq)


def parse_yaml(text: str, source_name: str = "<string>") -> Any:
    """Parse YAML `text` (safe semantics, line-aware containers); errors name `source_name`."""
    try:
        return yaml.load(text, Loader=_LineLoader)  # noqa: S506 - _LineLoader is a SafeLoader
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or exc.context or "invalid YAML"
        raise ConfigError(f"invalid YAML: {problem}", file=source_name, line=line,
                          field=getattr(exc, "field", None) or None) from None
    except yaml.reader.ReaderError as exc:  # a NUL or other control character; not "marked"
        line = text.count("\n", 0, exc.position) + 1 if isinstance(exc.position, int) else None
        what = f"#x{exc.character:04x}" if isinstance(exc.character, int) else "a byte"
        raise ConfigError(f"invalid YAML: unacceptable character {what} ({exc.reason})",
                          file=source_name, line=line) from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"invalid YAML: {exc}", file=source_name) from None
    except ValueError as exc:  # e.g. an integer of more than 4,300 digits (Python's own limit)
        raise ConfigError(f"invalid YAML value: {clip(str(exc))}", file=source_name) from None


def load_yaml(path: str | os.PathLike[str]) -> Any:
    """Load one YAML file (UTF-8). A missing/unreadable/oversized file or a syntax error is a
    ConfigError; a file over `MAX_YAML_FILE_BYTES` is refused before it is read."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as handle:
            if os.fstat(handle.fileno()).st_size > MAX_YAML_FILE_BYTES:
                raise _too_big(name)
            data = handle.read(MAX_YAML_FILE_BYTES + 1)  # a pipe or device has no size
        if len(data) > MAX_YAML_FILE_BYTES:
            raise _too_big(name)
        text = data.decode("utf-8")
    except FileNotFoundError:
        raise ConfigError("file not found", file=name) from None
    except IsADirectoryError:
        raise ConfigError("is a directory, not a YAML file", file=name) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", file=name) from None
    except OSError as exc:
        raise ConfigError(f"cannot read file: {exc.strerror or exc}", file=name) from None
    return parse_yaml(text, name)


def _too_big(name: str) -> ConfigError:
    return ConfigError(f"file is larger than {MAX_YAML_FILE_BYTES // 1024} KiB; not a "
                       "hospital-fleet file (see fsm/config/limits.py)", file=name)


# --------------------------------------------------------------------------- field helpers


def field_path(parent: str, key: str | int) -> str:
    """`field_path("stations", 2) -> "stations[2]"`, `field_path("stations[2]", "x") -> "stations[2].x"`."""
    if isinstance(key, int) and not isinstance(key, bool):
        return f"{parent}[{key}]"
    return f"{parent}.{key}" if parent else str(key)


def describe(value: Any) -> str:
    """A short, YAML-flavoured description of a value for messages: 'abc', true, null, a list."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return clip(repr(value)) if value else "an empty string"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, float) and math.isnan(value):
        return ".nan"
    return clip(repr(value))


def line_of(container: Any, key: Any = _MISSING) -> int | None:
    """Source line of `container[key]` (or of the container itself); None if not from a file."""
    line: int | None = None
    if key is not _MISSING:
        if isinstance(container, YamlMap):
            line = container.key_line(key)
        elif isinstance(container, YamlList) and isinstance(key, int):
            line = container.item_line(key)
    if line is None:
        line = getattr(container, "line", None)
    return line or None


def config_error(problem: str, *, file: str | os.PathLike[str] | None, field: str | None = None,
                 container: Any = None, key: Any = _MISSING, line: int | None = None) -> ConfigError:
    """Build (not raise) a ConfigError; the line comes from `line` or from `container`/`key`."""
    if line is None and container is not None:
        line = line_of(container, key)
    return ConfigError(problem, file=os.fspath(file) if file is not None else None, line=line,
                       field=field or None)


_TYPE_NAMES = {
    bool: "true or false",
    int: "an integer",
    float: "a number",
    str: "a string",
    list: "a list",
    dict: "a mapping",
    type(None): "null",
}


def _type_ok(value: Any, types: tuple[type, ...]) -> bool:
    if isinstance(value, bool) and bool not in types:
        return False  # YAML true/false is never a number here
    return isinstance(value, types)


def _types_text(types: tuple[type, ...]) -> str:
    names = []
    numeric = int in types and float in types
    for kind in types:
        if numeric and kind in (int, float):
            if "a number" not in names:
                names.append("a number")
            continue
        names.append(_TYPE_NAMES.get(kind, f"a {kind.__name__}"))
    if len(names) <= 2:
        return " or ".join(names)
    return ", ".join(names[:-1]) + " or " + names[-1]


def _as_types(types: type | tuple[type, ...]) -> tuple[type, ...]:
    return types if isinstance(types, tuple) else (types,)


def expect_mapping(value: Any, *, file: str | os.PathLike[str] | None, field: str,
                   line: int | None = None) -> Mapping[Any, Any]:
    """`value` itself must be a mapping (e.g. a list item); returns it."""
    if not isinstance(value, Mapping):
        raise config_error(f"must be a mapping, got {describe(value)}", file=file, field=field,
                           line=line if line is not None else line_of(value))
    return value


def expect_list(value: Any, *, file: str | os.PathLike[str] | None, field: str,
                line: int | None = None) -> Sequence[Any]:
    """`value` itself must be a list; returns it."""
    if not isinstance(value, list):
        raise config_error(f"must be a list, got {describe(value)}", file=file, field=field,
                           line=line if line is not None else line_of(value))
    return value


def require(mapping: Mapping[Any, Any], key: str, types: type | tuple[type, ...],
            file: str | os.PathLike[str] | None = None, context: str = "") -> Any:
    """`mapping[key]`, which must exist and be of `types` (bool never counts as int/float)."""
    if key not in mapping:
        raise config_error("missing required field", file=file, field=field_path(context, key),
                           container=mapping)
    return _checked(mapping, key, _as_types(types), file, context)


def optional(mapping: Mapping[Any, Any], key: str, types: type | tuple[type, ...],
             file: str | os.PathLike[str] | None = None, context: str = "",
             default: Any = None) -> Any:
    """`mapping[key]` if present and not null, else `default`; if present it must be of `types`."""
    if mapping.get(key) is None:
        return default
    return _checked(mapping, key, _as_types(types), file, context)


def _checked(mapping: Mapping[Any, Any], key: str, types: tuple[type, ...],
             file: str | os.PathLike[str] | None, context: str) -> Any:
    value = mapping[key]
    if not _type_ok(value, types):
        raise config_error(f"must be {_types_text(types)}, got {describe(value)}", file=file,
                           field=field_path(context, key), container=mapping, key=key)
    return value


def require_str(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                context: str = "", *, allow_empty: bool = False) -> str:
    """A string field; blank strings are refused unless `allow_empty`."""
    value = require(mapping, key, str, file, context)
    return _non_blank(value, mapping, key, file, context, allow_empty)


@overload
def optional_str(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                 context: str = "", *, default: str, allow_empty: bool = False) -> str: ...
@overload
def optional_str(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                 context: str = "", default: None = None, *, allow_empty: bool = False) -> str | None: ...
def optional_str(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                 context: str = "", default: str | None = None, *,
                 allow_empty: bool = False) -> str | None:
    """An optional string field (absent or null: `default`)."""
    value = optional(mapping, key, str, file, context)
    if value is None:
        return default
    return _non_blank(value, mapping, key, file, context, allow_empty)


def _non_blank(value: str, mapping: Mapping[Any, Any], key: str,
               file: str | os.PathLike[str] | None, context: str, allow_empty: bool) -> str:
    if not allow_empty and not value.strip():
        raise config_error("must not be empty", file=file, field=field_path(context, key),
                           container=mapping, key=key)
    return value


def _check_range(value: float, mapping: Mapping[Any, Any], key: str,
                 file: str | os.PathLike[str] | None, context: str,
                 minimum: float | None, maximum: float | None, exclusive_minimum: bool) -> None:
    problem = None
    if minimum is not None and exclusive_minimum and not value > minimum:
        problem = f"must be greater than {minimum:g}, got {describe(value)}"
    elif minimum is not None and not value >= minimum:
        problem = f"must be at least {minimum:g}, got {describe(value)}"
    elif maximum is not None and not value <= maximum:
        problem = f"must be at most {maximum:g}, got {describe(value)}"
    if problem:
        raise config_error(problem, file=file, field=field_path(context, key), container=mapping,
                           key=key)


def require_number(mapping: Mapping[Any, Any], key: str,
                   file: str | os.PathLike[str] | None = None, context: str = "", *,
                   minimum: float | None = None, maximum: float | None = None,
                   exclusive_minimum: bool = False) -> float:
    """A finite int or float field (not a bool, not a quoted string), as float, optionally bounded."""
    value = require(mapping, key, (int, float), file, context)
    return _finite(value, mapping, key, file, context, minimum, maximum, exclusive_minimum)


@overload
def optional_number(mapping: Mapping[Any, Any], key: str,
                    file: str | os.PathLike[str] | None = None, context: str = "", *,
                    default: float, minimum: float | None = None,
                    maximum: float | None = None, exclusive_minimum: bool = False) -> float: ...
@overload
def optional_number(mapping: Mapping[Any, Any], key: str,
                    file: str | os.PathLike[str] | None = None, context: str = "",
                    default: None = None, *, minimum: float | None = None,
                    maximum: float | None = None, exclusive_minimum: bool = False) -> float | None: ...
def optional_number(mapping: Mapping[Any, Any], key: str,
                    file: str | os.PathLike[str] | None = None, context: str = "",
                    default: float | None = None, *, minimum: float | None = None,
                    maximum: float | None = None, exclusive_minimum: bool = False) -> float | None:
    """Like `require_number`, but absent or null gives `default`."""
    value = optional(mapping, key, (int, float), file, context)
    if value is None:
        return default
    return _finite(value, mapping, key, file, context, minimum, maximum, exclusive_minimum)


def _finite(value: float, mapping: Mapping[Any, Any], key: str,
            file: str | os.PathLike[str] | None, context: str, minimum: float | None,
            maximum: float | None, exclusive_minimum: bool) -> float:
    number = float(value)
    if not math.isfinite(number):
        raise config_error(f"must be a finite number, got {describe(value)}", file=file,
                           field=field_path(context, key), container=mapping, key=key)
    _check_range(number, mapping, key, file, context, minimum, maximum, exclusive_minimum)
    return number


def require_int(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                context: str = "", *, minimum: int | None = None,
                maximum: int | None = None) -> int:
    """An integer field (not a bool, not 2.5), optionally bounded."""
    value: int = require(mapping, key, int, file, context)
    _check_range(value, mapping, key, file, context, minimum, maximum, False)
    return value


@overload
def optional_int(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                 context: str = "", *, default: int, minimum: int | None = None,
                 maximum: int | None = None) -> int: ...
@overload
def optional_int(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                 context: str = "", default: None = None, *, minimum: int | None = None,
                 maximum: int | None = None) -> int | None: ...
def optional_int(mapping: Mapping[Any, Any], key: str, file: str | os.PathLike[str] | None = None,
                 context: str = "", default: int | None = None, *, minimum: int | None = None,
                 maximum: int | None = None) -> int | None:
    """Like `require_int`, but absent or null gives `default`."""
    value: int | None = optional(mapping, key, int, file, context)
    if value is None:
        return default
    _check_range(value, mapping, key, file, context, minimum, maximum, False)
    return value


def reject_unknown_keys(mapping: Mapping[Any, Any], allowed: Iterable[str],
                        file: str | os.PathLike[str] | None = None, context: str = "") -> None:
    """Refuse any key of `mapping` not in `allowed`, naming the first one and what is allowed."""
    allowed_set = set(allowed)
    for key in mapping:
        if key not in allowed_set:
            choices = ", ".join(sorted(allowed_set)) or "none"
            raise config_error(f"unknown field (allowed: {choices})", file=file,
                               field=field_path(context, str(key)), container=mapping, key=key)

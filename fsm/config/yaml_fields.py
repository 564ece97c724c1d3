"""The checks validators build on: each checks one field of a loaded mapping (`fsm.config.yaml_source`).

`require`, `optional`, `require_number`, `reject_unknown_keys`, ... raise a `ConfigError` whose
message is one line: ``stations.yaml:7: stations[2].x: must be a number, got 'abc'``. Field paths
are built with `fsm.config.errors.field_path`: ``field_path("stations", 2) == "stations[2]"``,
``field_path("stations[2]", "x") == "stations[2].x"``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, overload

from fsm.config.errors import ConfigError, clip, field_path
from fsm.config.yaml_source import YamlList, YamlMap

__all__ = [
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

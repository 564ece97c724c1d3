"""YAML that remembers where things came from (the field checks on top: `fsm.config.yaml_fields`).

`load_yaml(path)` has `yaml.safe_load` semantics (only plain data: mappings, lists, strings,
numbers, booleans, null, dates), except that every mapping is a `YamlMap` and every sequence a
`YamlList`, both plain `dict`/`list` subclasses that know their 1-based source line and the line of
each key or item. More differences: a key repeated within one mapping is an error (safe_load
keeps the last one silently); a file over `MAX_YAML_FILE_BYTES`, a document nested deeper than
`MAX_YAML_DEPTH` or of more than `MAX_YAML_NODES` nodes (an alias counts as the nodes it stands
for, so an "alias bomb" is refused while it is composed) and a recursive alias are errors; and
every failure is a `ConfigError` naming the file and line.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

import yaml

from fsm.config.errors import ConfigError, clip, field_path
from fsm.config.limits import MAX_YAML_DEPTH, MAX_YAML_FILE_BYTES, MAX_YAML_NODES

__all__ = ["YamlMap", "YamlList", "load_yaml", "parse_yaml"]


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

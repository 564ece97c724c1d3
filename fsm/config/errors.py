"""The error types a user mistake can raise; the CLI and the console turn them into one line."""

from __future__ import annotations

import re

from fsm.config.limits import MAX_MESSAGE_CHARS, MAX_QUOTED_VALUE_CHARS

_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def one_line(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """`text` on one line: line breaks become spaces, other control characters (a NUL) `\\x00`,
    cut to `limit` characters with '...'."""
    text = " ".join(text.splitlines())
    text = _CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", text)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def clip(text: str, limit: int = MAX_QUOTED_VALUE_CHARS) -> str:
    """A user's value for a message: one line, at most `limit` characters."""
    return one_line(text, limit)


def field_path(parent: str, key: str | int) -> str:
    """`field_path("stations", 2) -> "stations[2]"`, `field_path("stations[2]", "x") -> "stations[2].x"`."""
    if isinstance(key, int) and not isinstance(key, bool):
        return f"{parent}[{key}]"
    return f"{parent}.{key}" if parent else str(key)


class FleetInputError(Exception):
    """Bad input from a user: a file, a field, or a command argument. Its str() is one line."""

    def __init__(self, message: str, *, file: str | None = None, line: int | None = None,
                 field: str | None = None) -> None:
        self.file = file
        self.line = line
        self.field = field
        self.problem = message
        where = ""
        if file:
            where = f"{file}:{line}: " if line else f"{file}: "
        what = f"{field}: " if field else ""
        super().__init__(one_line(f"{where}{what}{message}"))


class ConfigError(FleetInputError):
    """A YAML file (stations, robots, task types, scenario, map, robot model) is invalid."""


class TaskRejected(FleetInputError):
    """A command (assign, cancel, reprioritise, ...) was refused; nothing was changed."""

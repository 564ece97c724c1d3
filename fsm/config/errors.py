"""The error types a user mistake can raise; the CLI and the console turn them into one line."""

from __future__ import annotations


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
        super().__init__(f"{where}{what}{message}")


class ConfigError(FleetInputError):
    """A YAML file (stations, robots, task types, scenario, map, robot model) is invalid."""


class TaskRejected(FleetInputError):
    """A command (assign, cancel, reprioritise, ...) was refused; nothing was changed."""

"""Who may do what (issue 13): the roles, the supervisor-only actions, and the roles file.

Two roles, `operator` and `supervisor`. A supervisor may do everything; an operator everything
except the actions in `SUPERVISOR_ONLY`: releasing an emergency stop, setting a task to priority 9
(STAT), cancelling a secure task, taking a robot out of service, and changing the roles. The task
manager asks `may(role, action)` before each of these, so the console and any other caller are
held to it; a refusal is one line from `Roles.refusal` and an audit row `refused`.

The roles file maps OS user names to roles (YAML, UTF-8):

```yaml
supervisors: [bob, carol]     # may do everything
operators: [alice, dave]      # may not do the supervisor-only actions
```

Both keys are optional lists of user names; a name in both lists is an error. A user the file
does not list is an operator (least privilege). No file at all means everyone is a supervisor,
as before roles existed. A bad file is a `ConfigError` naming the file, line and field.
"""

from __future__ import annotations

import enum
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import yaml

from fsm.config.errors import ConfigError, TaskRejected, field_path
from fsm.config.yaml_fields import config_error, describe, expect_list, reject_unknown_keys
from fsm.config.yaml_source import load_yaml

__all__ = ["Role", "Action", "SUPERVISOR_ONLY", "may", "Roles", "NotPermitted", "load_roles",
           "REFUSED", "ROLES_CHANGED", "ROLES_FILE_NAME"]

ROLES_FILE_NAME = "roles.yaml"
REFUSED = "refused"  # audit action: an operator asked for a supervisor-only action
ROLES_CHANGED = "roles_changed"  # audit action: a supervisor saved new roles


class Role(enum.StrEnum):
    OPERATOR = "operator"
    SUPERVISOR = "supervisor"


class Action(enum.StrEnum):
    """The actions the roles decide; each value is how a refusal names it."""

    RELEASE_EMERGENCY_STOP = "release the emergency stop"
    SET_PRIORITY_9 = "set a task to priority 9 (STAT)"
    CANCEL_SECURE_TASK = "cancel a secure task"
    TAKE_OUT_OF_SERVICE = "take a robot out of service"
    CHANGE_ROLES = "change the roles"


SUPERVISOR_ONLY: frozenset[Action] = frozenset(Action)
"""Every action in `Action` is for supervisors only (an operator's other commands are not listed)."""


def may(role: Role, action: Action) -> bool:
    """Whether `role` may do `action`."""
    return role is Role.SUPERVISOR or action not in SUPERVISOR_ONLY


class NotPermitted(TaskRejected):
    """A command the acting user's role does not allow; nothing was changed (the refusal is audited)."""


@dataclass(frozen=True)
class Roles:
    """Who is what. `configured` False: there is no roles file, everyone is a supervisor.
    `path`: the roles file this came from, or where a change is saved (None: not saved)."""

    supervisors: frozenset[str] = frozenset()
    operators: frozenset[str] = frozenset()
    configured: bool = False
    path: str | None = field(default=None, compare=False)

    @classmethod
    def of(cls, supervisors: Iterable[str] = (), operators: Iterable[str] = (),
           path: str | os.PathLike[str] | None = None) -> Roles:
        """Configured roles (as a roles file would give them)."""
        sup, ops = frozenset(supervisors), frozenset(operators)
        both = sorted(sup & ops)
        if both:
            raise ValueError(f"{both[0]!r} cannot be both a supervisor and an operator")
        return cls(sup, ops, True, None if path is None else os.fspath(path))

    def role_of(self, user: str) -> Role:
        """The role of OS user `user`: supervisor if listed so, or if there is no roles file."""
        if not self.configured or user in self.supervisors:
            return Role.SUPERVISOR
        return Role.OPERATOR

    def refusal(self, action: Action, user: str) -> str:
        """One line saying who may do `action`, e.g. "only a supervisor may release the emergency
        stop (you are alice, an operator; supervisors: bob)"."""
        names = ", ".join(sorted(self.supervisors)) or "none"
        return f"only a supervisor may {action.value} (you are {user}, an operator; supervisors: {names})"

    def summary(self) -> str:
        """One line for the audit: "supervisors: bob; operators: alice"."""
        if not self.configured:
            return "no roles file: everyone is a supervisor"
        return (f"supervisors: {', '.join(sorted(self.supervisors)) or 'none'}; "
                f"operators: {', '.join(sorted(self.operators)) or 'none'}")

    def to_dict(self) -> dict[str, list[str]]:
        return {"supervisors": sorted(self.supervisors), "operators": sorted(self.operators)}

    def save(self) -> None:
        """Write the roles file at `path` (atomically: a reader never sees half a file)."""
        if self.path is None:
            raise ValueError("these roles have no file to save to")
        folder = os.path.dirname(os.path.abspath(self.path))
        tmp = f"{self.path}.tmp"
        try:
            os.makedirs(folder, exist_ok=True)
            with open(tmp, "w", encoding="utf-8") as handle:
                handle.write("# hospital-fleet roles: OS user names; a user not listed is an operator\n")
                yaml.safe_dump(self.to_dict(), handle, sort_keys=False, default_flow_style=False)
            os.replace(tmp, self.path)
        except OSError as exc:
            raise TaskRejected(f"cannot write the roles file {self.path}: {exc.strerror or exc}",
                               field="roles") from None


def load_roles(path: str | os.PathLike[str]) -> Roles:
    """The roles in file `path`; a missing file gives `Roles(configured=False)` (everyone a
    supervisor) that remembers `path`. A bad file is a one-line `ConfigError` (file, line, field)."""
    name = os.fspath(path)
    if not os.path.exists(name):
        return Roles(path=name)
    data: Any = load_yaml(name)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise config_error(f"must be a mapping with supervisors and operators, got {describe(data)}",
                           file=name, container=data)
    reject_unknown_keys(data, ("supervisors", "operators"), name)
    lists: dict[str, list[str]] = {}
    for key in ("supervisors", "operators"):
        value = data.get(key, [])
        if value is None:
            value = []
        line = data.key_line(key) if hasattr(data, "key_line") else None
        items = expect_list(value, file=name, field=key, line=line)
        for i, user in enumerate(items):
            if not isinstance(user, str) or not user.strip():
                raise config_error(f"must be a user name (text), got {describe(user)}", file=name,
                                   field=field_path(key, i), container=items, key=i)
        lists[key] = [u.strip() for u in items]
    for i, user in enumerate(lists["operators"]):
        if user in lists["supervisors"]:
            raise config_error(f"{user!r} is also listed under supervisors; a user has one role",
                               file=name, field=field_path("operators", i), container=data.get("operators"),
                               key=i)
    try:
        return Roles.of(lists["supervisors"], lists["operators"], name)
    except ValueError as exc:  # pragma: no cover - checked above with the line
        raise ConfigError(str(exc), file=name) from None

"""Chain of custody for secure tasks (issue 13): the recipient PIN, its salted hash, the custody
actions, and what a PIN entry answers.

A secure task (its task type is secure, or it was marked secure) carries an item in a locked
drawer. The sender sets a recipient PIN of 4 to 8 digits; only a salted hash of it is kept
(`Task.pin_hash`, "pbkdf2$<iterations>$<salt hex>$<hash hex>", PBKDF2-HMAC-SHA256 with a random
16-byte salt), and it is checked with `hmac.compare_digest`. The PIN itself is never stored,
logged or printed.

The steps of one secure task, each a custody record (`CustodyAction`):
loaded (the task started: the item went into the drawer at its origin) -> awaiting_recipient (the
robot reached the station) -> pin_rejected (a wrong PIN; at most `MAX_PIN_TRIES`) ->
authenticated (the right PIN: the drawer opens) -> delivered (the wait at the station is over:
the task is completed). Three wrong PINs, no recipient within the custody timeout, or a cancel
once loaded send the item back: the task is *returning* (still ongoing, its `reason` says why)
until the robot reaches the origin, where it is `returned` (TaskStatus.RETURNED) and the drawer
stays locked.
"""

from __future__ import annotations

import enum
import hashlib
import hmac
import secrets
from dataclasses import dataclass
from typing import Any

from fsm.config.errors import TaskRejected
from fsm.task import Task

__all__ = [
    "CustodyAction",
    "PinResult",
    "MAX_PIN_TRIES",
    "DEFAULT_CUSTODY_TIMEOUT_S",
    "PIN_MIN_DIGITS",
    "PIN_MAX_DIGITS",
    "AUDIT_PREFIX",
    "check_pin",
    "hash_pin",
    "verify_pin",
    "is_returning",
]

PIN_MIN_DIGITS = 4
PIN_MAX_DIGITS = 8
MAX_PIN_TRIES = 3  # wrong PINs before the item goes back to where it was loaded
DEFAULT_CUSTODY_TIMEOUT_S = 300.0  # how long a robot waits for its recipient [s] (options.custody_timeout_s)
AUDIT_PREFIX = "custody."  # audit action of a custody record: "custody.loaded", ...

_SCHEME = "pbkdf2"
_ITERATIONS = 100_000  # PBKDF2-HMAC-SHA256; ~30 ms a hash here: a PIN is hashed once per task
_SALT_BYTES = 16


class CustodyAction(enum.StrEnum):
    """One step of the chain of custody; `audit` names its row in the audit table."""

    LOADED = "loaded"  # the secure task started: the item is in the locked drawer at its origin
    AWAITING_RECIPIENT = "awaiting_recipient"  # the robot is at the station, waiting for the PIN
    PIN_REJECTED = "pin_rejected"  # a wrong PIN was entered
    AUTHENTICATED = "authenticated"  # the right PIN: the drawer opens for the recipient
    DELIVERED = "delivered"  # the recipient took the item: the task is completed
    RETURNED = "returned"  # the item is back at its origin, still locked: the task is returned

    @property
    def audit(self) -> str:
        return AUDIT_PREFIX + self.value


@dataclass(frozen=True)
class PinResult:
    """What the robot's touch screen shows after a PIN entry."""

    robot: str
    task_id: int
    accepted: bool
    tries_left: int  # wrong PINs still allowed (0 once the item is going back)
    returning: bool  # the item goes back to its origin (this was the last try)

    @property
    def message(self) -> str:
        if self.accepted:
            return f"PIN accepted: {self.robot}'s drawer opens for task {self.task_id}"
        if self.returning:
            return (f"wrong PIN: no tries left; {self.robot} takes task {self.task_id} back to where "
                    "it was loaded")
        return f"wrong PIN: {self.tries_left} of {MAX_PIN_TRIES} tries left"


def check_pin(pin: Any, field: str = "pin") -> str:
    """The PIN if it is a text of 4 to 8 digits, else `TaskRejected` (the PIN is not in the message)."""
    if isinstance(pin, str) and PIN_MIN_DIGITS <= len(pin) <= PIN_MAX_DIGITS and pin.isascii() and pin.isdigit():
        return pin
    if isinstance(pin, bool) or not isinstance(pin, (str, int)):
        got = f"a {type(pin).__name__}"
    elif isinstance(pin, int):
        got = "a number (write it in quotes, which keeps leading zeros)"
    elif pin.isascii() and pin.isdigit():
        got = f"{len(pin)} digits"
    else:
        got = f"{len(pin)} characters, not all digits"
    raise TaskRejected(f"a recipient PIN must be {PIN_MIN_DIGITS} to {PIN_MAX_DIGITS} digits, got {got}",
                       field=field)


def hash_pin(pin: str, *, iterations: int = _ITERATIONS) -> str:
    """A salted hash of a checked PIN: "pbkdf2$<iterations>$<salt hex>$<hash hex>"."""
    salt = secrets.token_bytes(_SALT_BYTES)
    digest = hashlib.pbkdf2_hmac("sha256", check_pin(pin).encode(), salt, iterations)
    return f"{_SCHEME}${iterations}${salt.hex()}${digest.hex()}"


def verify_pin(pin: str, pin_hash: str | None) -> bool:
    """Whether `pin` matches `pin_hash` (constant-time comparison); False for a malformed hash."""
    try:
        scheme, iterations, salt_hex, digest_hex = (pin_hash or "").split("$")
        if scheme != _SCHEME:
            return False
        digest = hashlib.pbkdf2_hmac("sha256", pin.encode(), bytes.fromhex(salt_hex), int(iterations))
    except ValueError:
        return False
    return hmac.compare_digest(digest, bytes.fromhex(digest_hex))


def is_returning(task: Task) -> bool:
    """A loaded secure task on its way back to its origin: not final, and its `reason` says why."""
    return (task.secure and task.origin is not None and task.reason is not None
            and not task.status.is_final)

"""Who may open a task database, and why not: the one-manager OS lock, the writability checks
before anything is created, and SQLite's errors at open in words."""

from __future__ import annotations

import os
import socket
import sqlite3
import stat

from fsm.config.errors import ConfigError, clip

try:
    import fcntl

    _HAVE_FLOCK = True
except ImportError:  # pragma: no cover - Windows: no flock; one manager per file is then on trust
    _HAVE_FLOCK = False

LOCK_SUFFIX = ".lock"  # the sidecar lock file is "<db>.lock"


def explain_sqlite_error(exc: sqlite3.Error, fallback: str = "") -> str:
    """What an SQLite error at open means, in words (not "attempt to write a readonly database")."""
    text = str(exc)
    if "locked" in text or "busy" in text:
        return ("locked by another program (SQLite: database is locked); close the program "
                "that holds it (e.g. a sqlite3 shell) and try again")
    if "readonly" in text or "read-only" in text:
        return ("cannot be written (read-only file, folder or file system); hospital-fleet must "
                "record every task: make it writable or choose another --db")
    if "unable to open" in text:
        return "cannot be opened (a missing folder, or no permission)"
    return f"{fallback} ({clip(text)})" if fallback else clip(text)


def check_writable(path: str) -> None:
    """Refuse, before anything is opened or created, a database the program could not write."""
    folder = os.path.dirname(os.path.abspath(path))
    try:
        info = os.stat(path)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise ConfigError(f"cannot open task store: {exc.strerror or exc}", file=path) from None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise ConfigError("is a directory, not a task database", file=path)
    if info is not None and (not os.access(path, os.R_OK | os.W_OK) or not info.st_mode & 0o222):
        raise ConfigError("the task database is read-only; hospital-fleet must record every task: "
                          "make it writable (chmod u+w) or choose another --db", file=path)
    try:
        folder_mode = os.stat(folder).st_mode
    except OSError as exc:
        raise ConfigError(f"cannot open task store: its folder {clip(folder)!r}: "
                          f"{exc.strerror or exc}", file=path) from None
    if not os.access(folder, os.W_OK | os.X_OK) or not folder_mode & 0o222:
        what = "the database's folder" if info is not None else "cannot create the database: its folder"
        raise ConfigError(f"{what} {clip(folder)!r} is read-only; SQLite writes its journal "
                          "(-wal, -shm) and hospital-fleet its .lock file there: choose a writable "
                          "folder for --db", file=path)


def take_file_lock(path: str) -> int | None:
    """Lock `<path>.lock` (non-blocking flock) and write our pid and host into it; refuse in one
    line, naming the holder, if another process holds it. The OS drops the lock when we die."""
    if not _HAVE_FLOCK:  # pragma: no cover
        return None
    lock_path = path + LOCK_SUFFIX
    try:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as exc:
        raise ConfigError(f"cannot create the lock file {clip(lock_path)!r}: "
                          f"{exc.strerror or exc}", file=path) from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip() or "unknown process"
        os.close(fd)
        raise ConfigError(f"in use by another hospital-fleet ({clip(holder)}); one console or "
                          "simulate per task database: close it, or choose another --db",
                          file=path) from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode(), 0)
    return fd

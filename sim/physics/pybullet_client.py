"""pybullet, imported without its "pybullet build time" banner.

pybullet's C code prints the banner on the process's standard error when it is imported, and it
would then appear in the output of every command that runs a simulation. Every module of ours
imports pybullet from here: `from sim.physics.pybullet_client import pybullet`.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import types


def _import_quietly() -> types.ModuleType:
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(AttributeError, OSError, ValueError):
            stream.flush()
    try:
        libc = ctypes.CDLL(None)
    except OSError:
        libc = None
    devnull = os.open(os.devnull, os.O_WRONLY)
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        for fd in saved:
            os.dup2(devnull, fd)
        import pybullet  # a plain import statement, so that PyInstaller finds it
        if libc is not None:
            libc.fflush(None)  # anything the banner left in C's buffers goes to /dev/null too
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)
    module: types.ModuleType = pybullet  # no stubs: its functions are untyped
    return module


pybullet = _import_quietly()

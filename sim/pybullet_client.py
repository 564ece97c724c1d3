"""Connecting to pybullet without its "pybullet build time" banner on our standard output.

pybullet's C code prints the banner on the first `connect`; it would otherwise end up in the
output of every command that runs a simulation (and in output a tool reads).
"""

from __future__ import annotations

import ctypes
import os
import sys

import pybullet


def connect_direct() -> int:
    """`pybullet.connect(pybullet.DIRECT)` with the banner discarded; returns the client id."""
    try:
        sys.stdout.flush()
        stdout_fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real stdout (e.g. a frozen GUI app)
        return pybullet.connect(pybullet.DIRECT)
    saved = os.dup(stdout_fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, stdout_fd)
        client = pybullet.connect(pybullet.DIRECT)
        try:
            ctypes.CDLL(None).fflush(None)  # the banner may sit in C's stdout buffer: flush it here
        except (OSError, AttributeError):
            pass
    finally:
        os.dup2(saved, stdout_fd)
        os.close(saved)
        os.close(devnull)
    return client

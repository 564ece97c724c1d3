"""pybullet, imported without its "pybullet build time" banner on our standard output.

pybullet's C code prints the banner into C's stdout buffer at import time, and it would appear
at exit in the output of every command that runs a simulation (and in output a tool reads).
Every module of ours imports pybullet from here: `from sim.pybullet_client import pybullet`.
"""

from __future__ import annotations

import ctypes
import os
import sys


def _import_quietly():
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    try:
        sys.stdout.flush()
        stdout_fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real stdout (pytest capture, a frozen GUI app)
        stdout_fd = 1
    try:
        libc = ctypes.CDLL(None)
    except OSError:
        libc = None
    saved = os.dup(stdout_fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, stdout_fd)
        import pybullet
        if libc is not None:
            libc.fflush(None)  # push the banner out of C's buffer while stdout is /dev/null
    finally:
        os.dup2(saved, stdout_fd)
        os.close(saved)
        os.close(devnull)
    return pybullet


pybullet = _import_quietly()

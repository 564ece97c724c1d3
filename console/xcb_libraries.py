"""The system libraries Qt's xcb (X11) platform plugin loads, checked before Qt starts.

Without one of them Qt aborts the process (rc 134) with a message that names only
`libxcb-cursor0`, whatever is actually missing. `check_xcb_libraries()` tries to load each one
first and, when any is missing, raises one error naming them and the exact `apt install` line.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Callable, Mapping

from fsm.config.errors import FleetInputError

XCB_LIBRARIES: dict[str, str] = {
    "libxcb.so.1": "libxcb1",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libxkbcommon.so.0": "libxkbcommon0",
    "libxkbcommon-x11.so.0": "libxkbcommon-x11-0",
    "libxcb-cursor.so.0": "libxcb-cursor0",
    "libxcb-icccm.so.4": "libxcb-icccm4",
    "libxcb-keysyms.so.1": "libxcb-keysyms1",
    "libxcb-image.so.0": "libxcb-image0",
    "libxcb-render-util.so.0": "libxcb-render-util0",
    "libxcb-randr.so.0": "libxcb-randr0",
    "libxcb-shape.so.0": "libxcb-shape0",
    "libxcb-xkb.so.1": "libxcb-xkb1",
    "libxcb-util.so.1": "libxcb-util1",
}
"""Shared object -> the Debian/Ubuntu package that ships it (what `libqxcb.so` links against,
as `ldd` lists it for PySide6 6.x)."""


class MissingSystemLibraries(FleetInputError):
    """Libraries the display needs are not installed; its message is the fix."""


def uses_xcb(environ: Mapping[str, str] | None = None, platform: str | None = None) -> bool:
    """True when Qt will start its xcb plugin: Linux, an X display, no other platform asked for."""
    env = os.environ if environ is None else environ
    if (platform or sys.platform) != "linux":
        return False
    requested = env.get("QT_QPA_PLATFORM", "").split(";")[0].split(":")[0].strip()
    if requested:
        return requested == "xcb"
    if env.get("WAYLAND_DISPLAY") and env.get("XDG_SESSION_TYPE") == "wayland":
        return False  # Qt 6 picks its wayland plugin there
    return bool(env.get("DISPLAY"))


def _loadable(soname: str) -> bool:
    try:
        ctypes.CDLL(soname)
    except OSError:
        return False
    return True


def missing_xcb_packages(loadable: Callable[[str], bool] = _loadable) -> list[str]:
    """Debian packages of the xcb plugin's libraries that cannot be loaded, in table order."""
    return [package for soname, package in XCB_LIBRARIES.items() if not loadable(soname)]


def check_xcb_libraries(environ: Mapping[str, str] | None = None,
                        loadable: Callable[[str], bool] = _loadable) -> None:
    """Raise `MissingSystemLibraries` (one line: what is missing and the `apt install` that
    fixes it) when Qt is about to use xcb and cannot; do nothing otherwise."""
    if not uses_xcb(environ):
        return
    missing = missing_xcb_packages(loadable)
    if missing:
        raise MissingSystemLibraries(
            f"the X11 display needs system libraries that are not installed ({', '.join(missing)}); "
            f"install them with: sudo apt install {' '.join(missing)}")

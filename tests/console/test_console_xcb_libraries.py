"""The xcb library check that runs before Qt starts on X11."""

from __future__ import annotations

from pathlib import Path

import pytest

from console.xcb_libraries import (
    XCB_LIBRARIES,
    MissingSystemLibraries,
    check_xcb_libraries,
    uses_xcb,
)

ROOT = Path(__file__).resolve().parents[2]
X11 = {"DISPLAY": ":0"}


@pytest.mark.parametrize(("env", "expected"), [
    ({"DISPLAY": ":0"}, True),
    ({"DISPLAY": ":0", "QT_QPA_PLATFORM": "xcb"}, True),
    ({"DISPLAY": ":0", "QT_QPA_PLATFORM": "offscreen"}, False),
    ({"QT_QPA_PLATFORM": "wayland;xcb"}, False),
    ({"DISPLAY": ":0", "WAYLAND_DISPLAY": "wayland-0", "XDG_SESSION_TYPE": "wayland"}, False),
    ({}, False),
])
def test_only_an_x11_start_is_checked(env, expected):
    assert uses_xcb(env, platform="linux") is expected
    assert uses_xcb(env, platform="win32") is False


def test_missing_libraries_give_one_line_with_the_apt_install_that_fixes_them():
    absent = {"libxcb-icccm.so.4", "libxcb-keysyms.so.1"}
    with pytest.raises(MissingSystemLibraries) as caught:
        check_xcb_libraries(X11, loadable=lambda soname: soname not in absent)
    message = str(caught.value)
    assert "\n" not in message
    assert message.endswith("install them with: sudo apt install libxcb-icccm4 libxcb-keysyms1")


def test_nothing_is_raised_when_every_library_loads_or_qt_runs_offscreen():
    check_xcb_libraries(X11, loadable=lambda soname: True)
    check_xcb_libraries({"QT_QPA_PLATFORM": "offscreen"}, loadable=lambda soname: False)


def test_the_deb_depends_on_every_checked_library():
    control = (ROOT / "packaging" / "debian" / "control.in").read_text(encoding="utf-8")
    depends_line = next(line for line in control.splitlines() if line.startswith("Depends: "))
    depends = {d.split()[0] for d in depends_line.removeprefix("Depends: ").split(", ")}
    assert set(XCB_LIBRARIES.values()) <= depends


"""The application icon: ``hospital-fleet.svg`` and a 256 px ``hospital-fleet.png`` (drawn by
``packaging/make_icon.py``), used by the .desktop launcher and the installers."""

from __future__ import annotations

from pathlib import Path

#: The folder holding the bundled icons.
ICONS_DIR = Path(__file__).resolve().parent

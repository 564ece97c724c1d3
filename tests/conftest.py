"""Shared test setup: offscreen Qt, and fixtures every test package may use."""

from __future__ import annotations

import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

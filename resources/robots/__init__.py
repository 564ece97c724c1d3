"""Bundled robot models: one ``<name>.yaml`` per model, loaded by ``sim.robots.robot_model.load_robot_model``."""

from __future__ import annotations

from pathlib import Path

#: The folder holding the bundled ``*.yaml`` robot models.
ROBOTS_DIR = Path(__file__).resolve().parent

"""The PySide6 operator console: windows, widgets and the worker thread that owns the engine."""

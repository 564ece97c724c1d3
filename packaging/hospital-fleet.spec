# -*- mode: python ; coding: utf-8 -*-
# PyInstaller spec: the one-folder `hospital-fleet` program with every bundled resource.
#
#   pyinstaller --noconfirm --distpath build/pyinstaller --workpath build/pyinstaller-work packaging/hospital-fleet.spec
#
# (packaging/build.sh does this in a build venv, then archives it and builds the .deb.)
# Result: <distpath>/hospital-fleet/hospital-fleet (the executable) and _internal/ beside it,
# holding the Python packages and `resources/` at the same package paths as in site-packages,
# so `Path(resources.maps.__file__)` and `importlib.resources.files("resources")` work frozen.
import importlib.util
from pathlib import Path

from PyInstaller.utils.hooks import collect_data_files, collect_submodules

ROOT = Path(SPECPATH).resolve().parent  # noqa: F821  (SPECPATH is set by PyInstaller)

# The package data `resources/` must carry into the bundle (pyproject's package-data globs).
RESOURCE_DIRS = [
    "resources/maps/hospital",  # floor_plan.yaml, stations.yaml, the ROS export map.pgm + map.yaml
    "resources/maps/aws_hospital",  # the paper's world: map.yaml + aws_hospital.pgm, stations.yaml, LICENSE, NOTICE
    "resources/robots",         # robot models *.yaml
    "resources/scenarios",      # scenarios *.yaml (paper.yaml, hospital.yaml)
    "resources/fleet",          # task_types.yaml
    "resources/icons",          # hospital-fleet.svg / .png
]
REQUIRED_FILES = [
    "resources/maps/hospital/map.pgm",
    "resources/maps/hospital/map.yaml",
    "resources/maps/hospital/floor_plan.yaml",
    "resources/maps/hospital/stations.yaml",
    "resources/robots/tiago_base.yaml",
    "resources/robots/ridgeback.yaml",
    "resources/scenarios/paper.yaml",
    "resources/scenarios/hospital.yaml",
    "resources/fleet/task_types.yaml",
    "resources/icons/hospital-fleet.png",
]
DATA_PATTERNS = ["*.yaml", "*.yml", "*.pgm", "*.png", "*.svg", "*.desktop", "LICENSE", "NOTICE"]

# hospital_fleet/cli.py imports its subcommands by name (importlib), which PyInstaller cannot see.
SUBCOMMAND_MODULES = ["console.cli", "sim.engine.simulate_cli", "sim.experiment.cli", "sim.shift_report.cli"]
OUR_PACKAGES = ["hospital_fleet", "fsm", "sim", "console", "resources"]

datas = []
for package in ("resources",):
    datas += collect_data_files(package, includes=[f"**/{p}" for p in DATA_PATTERNS])
bundled = {f"{dest}/{Path(src).name}" for src, dest in datas}
missing = [f for f in REQUIRED_FILES if f not in bundled]
if missing:
    raise SystemExit(f"hospital-fleet.spec: resources missing from the installed package: {missing}")
for directory in RESOURCE_DIRS:
    if not any(d == directory for _, d in datas):
        raise SystemExit(f"hospital-fleet.spec: no data files collected under {directory}")

hiddenimports = []
for package in OUR_PACKAGES:
    hiddenimports += collect_submodules(package)
for module in SUBCOMMAND_MODULES:
    if importlib.util.find_spec(module) is not None:
        hiddenimports.append(module)
    else:
        print(f"hospital-fleet.spec: subcommand module {module} does not exist (yet); not bundled")
hiddenimports = sorted(set(hiddenimports))

# Not used by any code path: keep them out of the bundle.
excludes = [
    "tkinter", "_tkinter", "turtle", "idlelib", "pydoc_data",
    "IPython", "jupyter_client", "ipykernel", "notebook", "pytest", "_pytest", "pytestqt",
    "importlinter", "grimp", "PyInstaller",
    # Qt modules of the Essentials wheel that neither the console nor pyqtgraph's 2-D plots use
    # (pyqtgraph imports QtTest optionally; it does need QtOpenGL and QtOpenGLWidgets).
    "PySide6.QtNetwork", "PySide6.QtQml", "PySide6.QtQuick", "PySide6.QtQuickWidgets",
    "PySide6.QtQuickControls2", "PySide6.QtSql", "PySide6.QtTest", "PySide6.QtDesigner",
    "PySide6.QtHelp", "PySide6.QtUiTools", "PySide6.QtXml", "PySide6.QtConcurrent",
    "PySide6.QtDBus", "PySide6.QtPrintSupport", "PySide6.QtSvgWidgets",
    # pyqtgraph parts needing extras we do not ship (3-D OpenGL, Jupyter, examples).
    "pyqtgraph.opengl", "pyqtgraph.jupyter", "pyqtgraph.examples", "pyqtgraph.canvas",
    # matplotlib renders reports with Agg only.
    "matplotlib.backends.backend_qtagg", "matplotlib.backends.backend_qt", "matplotlib.backends.backend_qt5agg",
    "matplotlib.backends.backend_tkagg", "matplotlib.backends.backend_webagg", "matplotlib.backends.backend_gtk3agg",
]

a = Analysis(  # noqa: F821
    [str(ROOT / "packaging" / "entry.py")],
    pathex=[],
    binaries=[],
    datas=datas,
    hiddenimports=hiddenimports,
    hookspath=[],
    hooksconfig={"matplotlib": {"backends": ["Agg"]}},
    runtime_hooks=[],
    excludes=excludes,
    noarchive=False,
    optimize=0,
)
# Qt's GTK3 platform theme would load the build machine's cairo/pango copies next to the target's
# own GTK; Qt's built-in Fusion look needs neither.
DROP_BINARIES = ("PySide6/Qt/plugins/platformthemes/libqgtk3.so",)
a.binaries = [entry for entry in a.binaries if entry[0] not in DROP_BINARIES]

pyz = PYZ(a.pure)  # noqa: F821

exe = EXE(  # noqa: F821
    pyz,
    a.scripts,
    [],
    exclude_binaries=True,
    name="hospital-fleet",
    debug=False,
    bootloader_ignore_signals=False,
    strip=False,
    upx=False,
    console=True,
)
coll = COLLECT(  # noqa: F821
    exe,
    a.binaries,
    a.datas,
    strip=False,
    upx=False,
    name="hospital-fleet",
)

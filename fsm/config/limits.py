"""Upper bounds on every count and size a user's file or database can ask for, in one place.

Each bound is far above anything a real hospital needs and far below what would exhaust memory
or the clock: past it, the input is refused in one line at once instead of after minutes of work
or a MemoryError. Each comment says why the number is what it is.
"""

from __future__ import annotations

# A YAML file (scenario, stations, robots, floor plan, map.yaml). Our largest bundled file is the
# hospital floor plan, 6.4 KB; PyYAML (pure Python, as the line-aware loader must be) parsed a 1 MB
# task list in 5.4 s on our loaded 2-core machine, so 512 KiB is 80x that file and parses in < 3 s.
MAX_YAML_FILE_BYTES = 512 * 1024

# Nodes of one YAML document, with every alias counted as the nodes it expands to. A 512 KiB
# scenario holds ~70,000 nodes (5,000 tasks); an "alias bomb" of nine nested aliases is 10^9.
MAX_YAML_NODES = 200_000

# Nesting depth of one YAML document. Our formats nest at most 5 levels; Python's recursion
# limit (1,000 frames) is reached by the composer at ~300, so refuse long before.
MAX_YAML_DEPTH = 64

# Scheduled tasks of one scenario: the paper's runs have 3-12; 10,000 is hours of a 30-robot fleet.
MAX_SCENARIO_TASKS = 10_000

# Robots of one scenario: the paper has 3, our scale benchmark 30; each robot costs a pybullet body,
# a lidar and a planner every step, and 200 already runs far slower than real time.
MAX_SCENARIO_ROBOTS = 200

# Stations of one scenario or map: every station gets a cost-to-go field (~25 ms and one float32
# grid each) at start-up, so 2,000 is about a minute of warm-up and the memory of 2,000 grids.
MAX_STATIONS = 2_000

# Lidar rays per scan (`options.lidar_rays`): 4x the densest sensor we model (the Hokuyo
# UST-10LX, 1,081 steps); each ray is cast by pybullet every scan of every robot.
MAX_LIDAR_RAYS = 4_096

# A wait time at a station [s]: a whole day. Beyond that a robot holds its queue for ever.
MAX_WAIT_TIME_S = 24 * 3600.0

# `options.max_sim_time` [s]: a week of simulated time; a scheduled task's `at` must also lie
# before the run's max_sim_time (a task after the end would never be released).
MAX_SIM_TIME_S = 7 * 24 * 3600.0

# `experiment --seeds`: the paper's claim is measured over 10 seeds (our default); 1,000 seeds x 3
# conditions is already days of simulation on one machine.
MAX_EXPERIMENT_SEEDS = 1_000

# `experiment --jobs`: worker processes, each with its own pybullet world (~150 MB); more than 64
# exhausts memory before it adds speed on any machine we run on.
MAX_EXPERIMENT_JOBS = 64

# Cells of a map (image pixels or rasterised floor plan): 100 M cells is a 500 m x 500 m floor at
# 0.05 m, larger than any hospital; the grid, its inflations and distance fields cost ~10 bytes a
# cell, 1 GB at this size. A 20000 x 20000 image (400 M) is refused before it is decoded.
MAX_MAP_CELLS = 100_000_000

# A map image file (PGM/PNG) [bytes]: a 100 M-cell binary PGM is 100 MB; anything larger cannot be
# a map we accept, so it is refused before it is read.
MAX_MAP_IMAGE_BYTES = 128 * 1024 * 1024

# Characters of a user's value quoted in an error message: enough to recognise it, never a
# megabyte of expanded alias on the terminal.
MAX_QUOTED_VALUE_CHARS = 60

# Characters of a whole one-line error message (file path, field and problem).
MAX_MESSAGE_CHARS = 400

# How long opening a task database waits for a lock another program (e.g. the sqlite3 shell)
# holds on it [ms], before saying so. A hospital-fleet holder is found at once by its lock file.
DB_OPEN_BUSY_TIMEOUT_MS = 200

# How long a write waits for SQLite's own lock once the database is ours [ms] (only a reader such
# as a backup tool can hold it then).
DB_WRITE_BUSY_TIMEOUT_MS = 5_000

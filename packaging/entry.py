"""Entry script of the frozen (PyInstaller) program: the same `hospital_fleet.cli.main()` as the
installed `hospital-fleet` command, after `multiprocessing.freeze_support()`.

`hospital-fleet experiment` runs its seeds in a `ProcessPoolExecutor`. In a frozen program a
worker process is the executable started again with multiprocessing's arguments;
`freeze_support()` recognises them and runs the worker instead of the command line.
"""

from __future__ import annotations

import multiprocessing
import sys


def main() -> int:
    multiprocessing.freeze_support()
    from hospital_fleet.cli import main as cli_main

    return cli_main()


if __name__ == "__main__":
    sys.exit(main())

"""Run `python -m hospital_fleet ARGV` under a memory and CPU limit and report how it went.

    python _limited_run.py STDERR_FILE ARG...   ->  prints {"code": 2, "wall_s": 0.4, "max_rss_mb": 71}

A launcher of its own because a child's peak RSS counts the pages it inherited at fork: forked
straight from a pytest process that already holds Qt and pybullet, every case would "use" that
process's size. This small interpreter forks the CLI instead, sets the limits in its preexec_fn,
and reads the CLI's own peak from os.wait4.
"""

from __future__ import annotations

import json
import os
import resource
import signal
import subprocess
import sys
import time

MEMORY_LIMIT_BYTES = 1024 * 2**20  # address space: a runaway case dies here, not in swap
KILL_AFTER_S = 30


def _limit() -> None:  # in the child, between fork and exec
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT_BYTES, MEMORY_LIMIT_BYTES))
    resource.setrlimit(resource.RLIMIT_CPU, (KILL_AFTER_S, KILL_AFTER_S))


def main() -> None:
    err_path, argv = sys.argv[1], sys.argv[2:]
    with open(err_path, "wb") as err:
        start = time.perf_counter()
        child = subprocess.Popen([sys.executable, "-m", "hospital_fleet", *argv], stdin=subprocess.DEVNULL,
                                 stdout=subprocess.DEVNULL, stderr=err,
                                 preexec_fn=_limit)  # safe: this launcher has one thread
        while True:  # os.wait4, not Popen.wait: it gives this child's own peak memory
            done, status, usage = os.wait4(child.pid, os.WNOHANG)
            if done:
                break
            if time.perf_counter() - start > KILL_AFTER_S:
                os.kill(child.pid, signal.SIGKILL)
            time.sleep(0.01)
        wall_s = time.perf_counter() - start
        child.returncode = os.waitstatus_to_exitcode(status)  # reaped here; Popen must not wait
    print(json.dumps({"code": child.returncode, "wall_s": wall_s, "max_rss_mb": usage.ru_maxrss / 1024}))


if __name__ == "__main__":
    main()

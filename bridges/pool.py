"""Process pools for sweeps and quake maps whose workers never outlive their parent.

A worker ignores Ctrl-C (the parent handles it and terminates the pool) and exits when the parent
dies, however it dies (kill -9 included): on Linux the kernel sends it SIGKILL when its parent
exits (``prctl(PR_SET_PDEATHSIG)``); everywhere a watchdog thread checks every 0.5 s whether it has
been re-parented. The parent terminates the workers when it stops for any reason (an error in a
job, Ctrl-C, SIGTERM).
"""
from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from typing import Any, Callable, Sequence

PR_SET_PDEATHSIG = 1          # <linux/prctl.h>
WATCH_PERIOD = 0.5            # s between two checks of the watchdog


def _orphaned(parent: int) -> bool:
    return os.getppid() != parent


def _watch(parent: int) -> None:
    while True:
        time.sleep(WATCH_PERIOD)
        if _orphaned(parent):
            os._exit(1)


def _init_worker(parent: int) -> None:
    """Pool initializer: ignore SIGINT, die quietly on SIGTERM (the parent's own interrupt handler,
    inherited through fork, would print a traceback when the pool is terminated), die with the
    parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL))
        except (OSError, AttributeError):
            pass
    if _orphaned(parent):                        # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch, args=(parent,), daemon=True, name="parent-watchdog").start()


def map_jobs(fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int,
             progress: Callable[[int, int], None] | None = None, results: list[Any] | None = None) -> list[Any]:
    """``[fn(job) for job in jobs]`` in ``workers`` processes (in this process for one worker or
    one job), in order; ``progress(done, total)`` after each job. The results are appended to
    ``results`` (a new list by default) as they come, so a caller stopped by an exception keeps
    the ones finished before."""
    results = [] if results is None else results
    total = len(jobs)
    if workers <= 1 or total <= 1:
        for job in jobs:
            results.append(fn(job))
            if progress:
                progress(len(results), total)
        return results
    pool = multiprocessing.Pool(min(workers, total), initializer=_init_worker, initargs=(os.getpid(),))
    try:
        for res in pool.imap(fn, jobs):
            results.append(res)
            if progress:
                progress(len(results), total)
        pool.close()
    finally:
        pool.terminate()                         # at once on an error or a signal; no-op when done
        pool.join()
    return results

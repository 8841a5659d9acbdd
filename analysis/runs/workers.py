"""What every worker process of a sweep's pool does first: leave Ctrl-C to its parent, and die with it.

A Ctrl-C at a terminal reaches every process of the foreground group; a
worker ignores it, so that the parent alone handles it (it ends the pool and
prints one line) and no worker prints a traceback. A worker whose parent is
gone (killed with SIGKILL, which no handler sees) has no one to send results
to: on Linux the kernel kills it when the parent dies
(``prctl(PR_SET_PDEATHSIG, SIGKILL)``); a parent that died before that call
is noticed by the parent-id check just after it.
"""

from __future__ import annotations

import ctypes
import os
import signal

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def die_with_parent(parent_pid: int) -> None:
    """Ask the kernel to kill this process when its parent dies; exit now if parent_pid is already gone."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the parent-id check below is the only guard
        pass
    if os.getppid() != parent_pid:
        os._exit(0)


def init_worker(parent_pid: int) -> None:
    """Pool initializer: ignore SIGINT (the parent handles it) and end with the parent (see the module)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)

"""A Ctrl-C or a closed pipe ends a command with one line and a conventional exit status, never a traceback.

Ctrl-C (SIGINT) sets a flag and raises KeyboardInterrupt; whatever the
interrupted code then raises (an import can turn it into an ImportError), the
command ends with one line saying what was kept and how to go on, and exit
status 130 (128 + SIGINT, as a shell reports it). Nothing partial is left:
every store row is committed whole, and every output file is renamed into
place only when complete. A reader that closes the pipe early (``export | head``)
ends the command quietly with status 141 (128 + SIGPIPE), as a shell tool
killed by SIGPIPE does.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys

EXIT_INTERRUPTED = 128 + signal.SIGINT
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE

_state = {"interrupted": False}


def _on_sigint(signum, frame):
    _state["interrupted"] = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def sigint_flagged():
    """Within the block, SIGINT flags :func:`interrupted` and raises KeyboardInterrupt (main thread only)."""
    _state["interrupted"] = False
    try:
        previous = signal.signal(signal.SIGINT, _on_sigint)
    except ValueError:  # not the main thread: no handler can be set there
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def interrupted() -> bool:
    """Whether a SIGINT arrived inside the current :func:`sigint_flagged` block."""
    return _state["interrupted"]


_WRITES_STORE = {"sweep", "validate", "sensitivity", "study", "atlas"}


def kept_line(command: str, args) -> str:
    """What an interrupted command kept and how to resume it, in one line."""
    parts = []
    store = getattr(args, "store", None)
    if command == "convergence" and getattr(args, "grid_step", None) is not None:
        store = getattr(args, "store_dir", None)
    if store and (command in _WRITES_STORE or command == "convergence"):
        parts.append(f"every trial committed before it is kept in {store}; rerun the same command to resume "
                     f"(stored trials are not solved again)")
    output = getattr(args, "output", None)
    if output and output != "-":
        parts.append(f"-o {output}: no partial file (each is renamed into place only when whole)")
    if not parts:
        parts.append("nothing was stored or written; rerun the command")
    return f"compliant-grasp {command}: interrupted; " + "; ".join(parts)


def interrupted_exit(command: str, args, stream=None) -> int:
    """Print :func:`kept_line` and return :data:`EXIT_INTERRUPTED`."""
    (stream or sys.stderr).write(kept_line(command, args) + "\n")
    return EXIT_INTERRUPTED


def broken_pipe_exit() -> int:
    """stdout's reader is gone: point stdout at /dev/null (so the exit flush is quiet) and return 141."""
    with contextlib.suppress(OSError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return EXIT_BROKEN_PIPE


@contextlib.contextmanager
def starting():
    """Loading the CLI's modules (seconds: MuJoCo, numba): a Ctrl-C then exits 130 with one line (a module
    interrupted half-loaded cannot be used, so the process ends at once)."""
    with sigint_flagged():
        try:
            yield
        except BaseException:
            if not interrupted():
                raise
            sys.stderr.write("compliant-grasp: interrupted while starting; nothing was stored or written\n")
            sys.stderr.flush()
            os._exit(EXIT_INTERRUPTED)  # nothing is open yet; a SystemExit here would end as a SIGINT death

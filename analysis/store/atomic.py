"""Output files written whole or not at all: to a temporary name in the same folder, then renamed.

A failure while writing (a full disk, a killed process between write and
rename aside) removes the temporary file and leaves any earlier file at the
path as it was. A path that exists and is not a regular file (``/dev/stdout``,
a pipe) is written directly: renaming over it would replace the device.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_output(path, mode: str = "w", **open_kw):
    """Open path for writing as a temporary file in its folder; on a clean exit flush, fsync and rename it
    onto path, on an exception remove it. The folder must exist."""
    path = Path(path)
    if path.exists() and not path.is_file():
        with open(path, mode, **open_kw) as f:
            yield f
        return
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, mode, **open_kw) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_text_atomic(path, text: str) -> None:
    """Write text to path through :func:`atomic_output`."""
    with atomic_output(path, "w") as f:
        f.write(text)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask

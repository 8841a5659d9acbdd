"""Output files written whole or not at all: to a temporary name in the same folder, then renamed.

A failure while writing (a full disk, a file-size limit, an unwritable folder)
removes the temporary file and leaves any earlier file at the path as it was;
a process killed before the rename leaves the hidden temporary file, never a
partial file at the path. The temporary name keeps the path's suffix
(``.<name>.partial-XXXX<suffix>``), so writers that choose the format by the
file name (imageio's GIF and MP4 writers) write the right one. A path that
exists and is not a regular file (``/dev/stdout``, a pipe) is written directly:
renaming over it would replace the device.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside path for a writer to fill; on a clean exit fsync it and rename it onto
    path, on an exception remove it. The folder must exist."""
    path = Path(path)
    if path.exists() and not path.is_file():
        yield path
        return
    try:
        fd, name = tempfile.mkstemp(prefix=f".{path.stem}.partial-", suffix=path.suffix, dir=path.parent)
    except OSError as e:
        raise _naming(e, path) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(e, OSError) and e.filename in (None, name):
            raise _naming(e, path) from None
        raise


def _naming(error: OSError, path: Path) -> OSError:
    """The error as the user's path meets it: the temporary file is ours, path is theirs."""
    return type(error)(error.errno, error.strerror or str(error), str(path))


@contextlib.contextmanager
def atomic_output(path, mode: str = "w", **open_kw):
    """Open path for writing through :func:`atomic_path`: the file object of its temporary file."""
    with atomic_path(path) as tmp, open(tmp, mode, **open_kw) as f:
        yield f


def write_text_atomic(path, text: str) -> None:
    """Write text to path through :func:`atomic_output`."""
    with atomic_output(path, "w") as f:
        f.write(text)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask

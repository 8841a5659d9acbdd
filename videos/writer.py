"""Writing frames to MP4 (H.264 through imageio-ffmpeg) or GIF, chosen by the file's extension."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import numpy as np

from compliant_grasp.models import ParameterError
from compliant_grasp.models.atomic_file import atomic_output, atomic_path

FORMATS = (".mp4", ".gif")


def check_output(path, width: int, height: int) -> Path:
    """Validate an output path before any rendering: known extension, writable folder (created
    if missing), even frame size for H.264. Raises ParameterError naming what is wrong."""
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in FORMATS:
        raise ParameterError(f"output={str(path)!r} has extension {ext or '(none)'!r}; valid: {', '.join(FORMATS)}")
    if ext == ".mp4" and (width % 2 or height % 2):
        raise ParameterError(f"width={width}, height={height}: H.264 (MP4) needs both even; use even sizes or a .gif")
    check_folder(p.parent)
    if p.exists() and (p.is_dir() or not os.access(p, os.W_OK)):
        raise ParameterError(f"output={str(path)!r} is not writable")
    return p


def check_folder(folder) -> Path:
    """Create folder if missing and require it writable; ParameterError otherwise."""
    d = Path(folder) if str(folder) else Path(".")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ParameterError(f"output folder {str(d)!r} cannot be created: {e.strerror or e}") from None
    if not d.is_dir() or not os.access(d, os.W_OK | os.X_OK):
        raise ParameterError(f"output folder {str(d)!r} is not writable")
    return d


def write_video(path, frames, fps: float) -> Path:
    """Write frames (sequence of (height, width, 3) uint8) at fps [1/s]; returns the path.

    MP4: H.264, yuv420p (plays everywhere), frame size kept exactly. GIF: an
    adaptive palette per frame, looping forever, frame delays rounded to 10 ms
    (the GIF format's unit).
    """
    import imageio.v2 as imageio

    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        raise ParameterError(f"output={str(path)!r}: valid extensions: {', '.join(FORMATS)}")
    if p.suffix.lower() == ".gif":
        import imageio.v3 as iio

        # encoded in memory, then written whole: a failed write leaves no partial GIF (nor a half-closed writer)
        data = iio.imwrite("<bytes>", np.stack(list(frames)), extension=".gif", duration=1000.0 / fps, loop=0)
        with atomic_output(p, "wb") as f:
            f.write(data)
        return p
    with atomic_path(p) as tmp:  # ffmpeg writes the temporary file; a failed or killed render leaves no partial MP4
        with imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
                                macro_block_size=1, quality=7, ffmpeg_log_level="quiet") as w:
            for f in frames:
                w.append_data(f)
        if not complete_mp4(tmp):  # ffmpeg reports a write error (a full disk) only on its own stderr
            raise OSError(errno.EIO, "the video encoder wrote an incomplete MP4 (disk full?)", str(p))
    return p


def complete_mp4(path) -> bool:
    """Whether path is a whole MP4: top-level boxes that start with ftyp, hold a moov and end at the file's end."""
    data = Path(path).read_bytes()
    names, at = [], 0
    while at + 8 <= len(data):
        size = int.from_bytes(data[at:at + 4], "big")
        if size == 1 and at + 16 <= len(data):
            size = int.from_bytes(data[at + 8:at + 16], "big")
        if size < 8:
            return False
        names.append(data[at + 4:at + 8])
        at += size
    return at == len(data) and names[:1] == [b"ftyp"] and b"moov" in names

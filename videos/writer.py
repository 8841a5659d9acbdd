"""Writing frames to MP4 (H.264 through imageio-ffmpeg) or GIF, chosen by the file's extension."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from compliant_grasp.models import ParameterError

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
    if p.suffix.lower() == ".mp4":
        with imageio.get_writer(p, format="FFMPEG", mode="I", fps=fps, codec="libx264", pixelformat="yuv420p",
                                macro_block_size=1, quality=7, ffmpeg_log_level="error") as w:
            for f in frames:
                w.append_data(f)
    elif p.suffix.lower() == ".gif":
        import imageio.v3 as iio

        iio.imwrite(p, np.stack(list(frames)), extension=".gif", duration=1000.0 / fps, loop=0)
    else:
        raise ParameterError(f"output={str(path)!r}: valid extensions: {', '.join(FORMATS)}")
    return p

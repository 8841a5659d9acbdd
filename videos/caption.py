"""Burning caption text into RGB frames, rendered with matplotlib's Agg backend (no GUI, no new dependency)."""

from __future__ import annotations

import numpy as np


class Captioner:
    """Draws up to a few lines of monospaced text on a translucent band at the top of a frame.

    width, height: frame size [px]; font_px: text height [px] (default: scaled to the width).
    """

    def __init__(self, width: int, height: int, font_px: float | None = None):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.width, self.height = int(width), int(height)
        self.font_px = float(font_px) if font_px else max(8.0, self.width / 62.0)
        dpi = 100.0
        self._fig = Figure(figsize=(self.width / dpi, self.height / dpi), dpi=dpi)
        self._fig.patch.set_alpha(0.0)
        self._canvas = FigureCanvasAgg(self._fig)
        self._text = self._fig.text(
            4.0 / self.width, 1.0 - 3.0 / self.height, "", ha="left", va="top", family="monospace",
            fontsize=self.font_px * 72.0 / dpi, color="white", linespacing=1.15,
            bbox=dict(boxstyle="square,pad=0.25", facecolor="black", alpha=0.55, edgecolor="none"))

    def burn(self, frame: np.ndarray, lines) -> np.ndarray:
        """A copy of frame (height, width, 3) uint8 with the lines of text composited on top."""
        if frame.shape != (self.height, self.width, 3):
            raise ValueError(f"frame has shape {frame.shape}, expected {(self.height, self.width, 3)}")
        self._text.set_text("\n".join(lines))
        self._canvas.draw()
        rgba = np.asarray(self._canvas.buffer_rgba(), dtype=np.float32)
        alpha = rgba[..., 3:4] / 255.0
        out = frame.astype(np.float32) * (1.0 - alpha) + rgba[..., :3] * alpha
        return np.clip(out + 0.5, 0, 255).astype(np.uint8)

"""Burning caption text into RGB frames: Pillow draws matplotlib's bundled DejaVu Sans Mono
(both already dependencies of the package), a few milliseconds a frame."""

from __future__ import annotations

import numpy as np

LINE_SPACING = 1.2  # line height / font size


class Captioner:
    """Draws lines of monospaced text on a translucent black band at the top of a frame.

    width, height: frame size [px]; font_px: text height [px] (default: scaled to the width).
    """

    def __init__(self, width: int, height: int, font_px: int | None = None):
        from matplotlib import font_manager
        from PIL import ImageFont

        self.width, self.height = int(width), int(height)
        self.font_px = int(font_px) if font_px else max(8, round(self.width / 60))
        path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans Mono"))
        self._font = ImageFont.truetype(path, self.font_px)
        self._pad = max(2, self.font_px // 3)

    def band_height(self, n_lines: int) -> int:
        """Height of the band that n_lines of text take [px]."""
        return int(round(n_lines * self.font_px * LINE_SPACING)) + 2 * self._pad

    def _fit(self, line: str, room: float) -> str:
        """The line, cut with an ellipsis to fit room [px]."""
        if self._font.getlength(line) <= room:
            return line
        while line and self._font.getlength(line + "\u2026") > room:
            line = line[:-1]
        return line + "\u2026"

    def burn(self, frame: np.ndarray, lines) -> np.ndarray:
        """A copy of frame (height, width, 3) uint8 with the lines of text composited on top."""
        from PIL import Image, ImageDraw

        if frame.shape != (self.height, self.width, 3):
            raise ValueError(f"frame has shape {frame.shape}, expected {(self.height, self.width, 3)}")
        lines = list(lines)
        out = frame.copy()
        if not lines:
            return out
        band = min(self.height, self.band_height(len(lines)))
        room = self.width - 2 * self._pad
        lines = [self._fit(line, room) for line in lines]
        text_w = max(self._font.getlength(line) for line in lines)
        band_w = min(self.width, int(np.ceil(text_w)) + 2 * self._pad)
        region = Image.fromarray(out[:band, :band_w]).convert("RGBA")
        layer = Image.new("RGBA", region.size, (0, 0, 0, 140))
        draw = ImageDraw.Draw(layer)
        step = self.font_px * LINE_SPACING
        for i, line in enumerate(lines):
            draw.text((self._pad, self._pad + i * step), line, font=self._font, fill=(255, 255, 255, 255))
        out[:band, :band_w] = np.asarray(Image.alpha_composite(region, layer).convert("RGB"))
        return out

"""Headless rendering of grasp videos with the analytic finger drawn as a ghost.

``render_trial`` renders one engine trial (MP4 or GIF by extension) and
``render_gallery`` one video per outcome class plus the paper's optimum and a
contact sheet. Rendering needs a headless GL backend, chosen with ``gl=``
('egl' by default, or 'osmesa'); heavy imports happen inside the functions.
"""

from .gallery import CLASSES, OPTIMUM, Entry, Gallery, find_examples, render_gallery
from .gl import BACKENDS, RenderError
from .render import Rendered, render_trial

__all__ = ["BACKENDS", "CLASSES", "OPTIMUM", "Entry", "Gallery", "RenderError", "Rendered", "find_examples",
           "render_gallery", "render_trial"]

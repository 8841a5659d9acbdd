"""Headless rendering of grasp videos with the analytic finger drawn as a ghost.

``render_trial`` renders one engine trial (MP4 or GIF by extension) and
``render_gallery`` one video per outcome class plus the paper's optimum and a
contact sheet; ``render_grasp`` the grasp test after a push (problem.md section 8): the push to the stop,
the close and the compliant hold with its disturbance. Rendering needs a headless GL backend, chosen with ``gl=``
('egl' by default, or 'osmesa'); heavy imports happen inside the functions.
"""

from .gallery import CLASSES, OPTIMUM, Entry, Gallery, find_examples, render_gallery
from .gl import BACKENDS, RenderError
from .grasp_video import RenderedGrasp, render_grasp
from .render import Rendered, render_trial

__all__ = ["BACKENDS", "CLASSES", "OPTIMUM", "Entry", "Gallery", "RenderError", "Rendered", "RenderedGrasp",
           "find_examples", "render_gallery", "render_grasp", "render_trial"]

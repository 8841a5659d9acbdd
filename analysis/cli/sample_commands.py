"""``compliant-grasp samples``: regenerate the committed sample outputs (``videos/samples/``, ``models/xml/``)."""

from __future__ import annotations

from compliant_grasp.analysis.jobs.samples import ROOT, make_samples


def add_parser(sub) -> None:
    """Register the ``samples`` subcommand on the top-level subparsers."""
    p = sub.add_parser("samples", help="regenerate the committed samples (README GIF, Figure 4 images, MJCF)")
    p.add_argument("-o", "--output", default=str(ROOT / "videos" / "samples"),
                   help="folder of the GIF and Figure 4 images and their .json sidecars (default: videos/samples)")
    p.add_argument("--xml-dir", default=str(ROOT / "models" / "xml"),
                   help="folder of the MJCF (default: models/xml)")
    p.add_argument("--only", default="mjcf,gif,figure4",
                   help="comma-separated samples to make: mjcf, gif, figure4 (default: all three)")
    p.add_argument("--figure4-store", default=None,
                   help="store of the full 5-deg grid swept by both backends, for the Figure 4 images "
                        "(without it they are left as committed)")
    p.add_argument("--gl", choices=("egl", "osmesa"), default=None, help="offscreen OpenGL backend for the GIF")


def cmd_samples(args) -> int:
    only = tuple(s.strip() for s in args.only.split(",") if s.strip())
    make_samples(args.output, args.xml_dir, only=only, figure4_store=args.figure4_store, gl=args.gl)
    return 0


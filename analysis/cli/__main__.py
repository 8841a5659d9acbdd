"""``python -m compliant_grasp.analysis.cli``: the same as the ``compliant-grasp`` console script."""

from .main import main

raise SystemExit(main())

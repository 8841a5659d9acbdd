"""What the stored trials say: workspaces, the comparison of the two backends, the paper's claims, the readings.

Public surface: :func:`load_scans` and :func:`workspace` (``(xc)max`` of every
design under any reading, from the store, without solving),
:func:`confusion` and :func:`xc_max_agreement` (engine against analytic),
:func:`evaluate` (the paper's claims on a workspace) and
:func:`reading_study` / :func:`threshold_curves` (how the results depend on
the named readings); :func:`strata` (the agreement per stratum: quasi-static,
snap, degenerate) and the snap statistics of :mod:`.snaps`. The grasp test
judged by theory: :func:`verdict_agreement` (engine rigid verdicts against the
closure LP on the engine's closed contacts, disagreements classed),
:func:`critical_friction_cases` / :func:`score_critical_friction`,
:func:`strength_correlation`, :func:`reading_predictions` (the closure
readings as predictions of the hold) and :func:`mirror_statistics`.
"""

from .claims import ClaimResult, evaluate
from .compare import LABELS, Confusion, Disagreement, XcMaxAgreement, confusion, non_degenerate, xc_max_agreement
from .reading_study import (
    NAMED_DESIGNS, PAPER_XC_MAX, READINGS, StudyRow, ThresholdCurve, named_cells, reading_study, threshold_curves,
)
from .workspace import (
    CellWorkspace, Scans, Workspace, cut_at_first_success, dominant_options, load_scans, workspace,
)
from .snaps import (
    SNAP_CONFIG_TOL, SNAP_TRAVEL_TOL, JamClass, SnapCounts, SnapDecided, SnapMatches, SnapReport, collect_snaps, jam_classes,
    rest_site, seen_by_the_engine, settled_gap, snap_counts, snap_decided, snap_matches,
)
from .grasp_agreement import CAUSES, VerdictAgreement, VerdictRow, near_links, theories, verdict_agreement
from .grasp_friction import (
    FrictionCase, FrictionScore, StrengthCorrelation, critical_friction_cases, score_critical_friction,
    strength_correlation,
)
from .grasp_readings import (
    GRASP_READINGS, MIRROR_CLASSES, MirrorStatistics, ReadingTable, mirror_class, mirror_statistics,
    reading_predictions,
)
from .strata import GOOD_OUTCOMES, GOOD_XC, STRATA, Strata, Stratum, reproduced, strata, strata_headline

__all__ = [
    "CellWorkspace", "ClaimResult", "Confusion", "Disagreement", "LABELS", "NAMED_DESIGNS", "PAPER_XC_MAX",
    "READINGS", "Scans", "StudyRow", "ThresholdCurve", "Workspace", "XcMaxAgreement", "confusion",
    "cut_at_first_success", "dominant_options", "evaluate", "load_scans", "named_cells", "non_degenerate", "reading_study", "threshold_curves",
    "workspace", "xc_max_agreement",
    "SNAP_CONFIG_TOL", "SNAP_TRAVEL_TOL", "JamClass", "SnapCounts", "SnapDecided", "SnapMatches", "SnapReport", "collect_snaps",
    "jam_classes", "rest_site", "seen_by_the_engine", "settled_gap", "snap_counts", "snap_decided", "snap_matches", "STRATA", "Strata", "Stratum", "strata",
    "strata_headline", "GOOD_OUTCOMES", "GOOD_XC", "reproduced",
    "CAUSES", "VerdictAgreement", "VerdictRow", "near_links", "theories", "verdict_agreement", "FrictionCase",
    "FrictionScore", "StrengthCorrelation", "critical_friction_cases", "score_critical_friction",
    "strength_correlation", "GRASP_READINGS", "MIRROR_CLASSES", "MirrorStatistics", "ReadingTable", "mirror_class",
    "mirror_statistics", "reading_predictions",
]

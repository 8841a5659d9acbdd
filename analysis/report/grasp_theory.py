"""The grasp section's comparison with rigid-body theory on the engine's own closed contacts (problem.md section 8).

For every finger grasp test that ran cleanly: the engine's rigid verdict against
:func:`models.grasp_theory.rigid_verdict` on the closed contacts (both fingers
and the face), the disagreements counted by (engine, theory) pair, and the rank
correlation (Spearman) of the compliant strength with the Ferrari-Canny epsilon.
"""

from __future__ import annotations

import html
import math
from collections import Counter

import numpy as np

from compliant_grasp.models import GraspResult
from compliant_grasp.models.grasp_theory import ferrari_canny, rigid_verdict


def _theory(t: GraspResult) -> tuple[str, float] | None:
    """Theory's (rigid verdict, Ferrari-Canny epsilon) on the test's closed contacts; None without contacts."""
    c = t.closed
    if c is None or not c.contacts:
        return None
    args = (c.points(), c.normals(), np.asarray(c.centre, dtype=float), c.r, t.scenario.mu)
    try:
        epsilon = ferrari_canny(*args)
    except ValueError:  # a flat wrench set (fewer contacts than the plane needs): no ball
        epsilon = 0.0
    return rigid_verdict(*args).value, epsilon


def spearman(x, y) -> float:
    """Spearman's rank correlation of two equal-length samples (average ranks for ties; NaN below 3 pairs)."""
    from scipy.stats import spearmanr

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    if keep.sum() < 3:
        return math.nan
    return float(spearmanr(x[keep], y[keep]).statistic)


def compare(tests: list[GraspResult]) -> dict:
    """Verdict agreement, its disagreements by (engine, theory), and the strength-epsilon correlation."""
    pairs, strength, epsilon = Counter(), [], []
    for t in tests:
        if t.hold is None:
            continue
        theory = _theory(t)
        engine_v = t.hold.verdict.value
        theory_v = theory[0] if theory is not None else "none"
        pairs[engine_v, theory_v] += 1
        if theory is not None:
            strength.append(min(t.hold.strength_min, 1e9))
            epsilon.append(theory[1])
    n = sum(pairs.values())
    agree = sum(v for (a, b), v in pairs.items() if a == b)
    return {"tests": n, "agreement": agree / n if n else None,
            "pairs": {f"engine {a} / theory {b}": v for (a, b), v in sorted(pairs.items())},
            "strength_vs_ferrari_canny_spearman": spearman(strength, epsilon), "correlated": len(strength)}


def theory_section(d) -> tuple[str, dict]:
    """(HTML, numbers) of the theory comparison over a GraspData's clean finger tests."""
    tests = [t for g in d.tested for t in g.tests() if t.status.value == "ok"]
    c = compare(tests)
    rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{v}</td></tr>" for k, v in c["pairs"].items())
    agree = "-" if c["agreement"] is None else f"{100 * c['agreement']:.1f} %"
    rho = c["strength_vs_ferrari_canny_spearman"]
    text = (f"<p>Rigid verdict against rigid-body theory on the engine's own closed contacts: {agree} of "
            f"{c['tests']:,} finger grasp tests agree. Spearman rank correlation of the compliant strength with the "
            f"Ferrari-Canny epsilon: {'-' if not math.isfinite(rho) else f'{rho:.3f}'} over {c['correlated']:,} "
            f"tests.</p><table><thead><tr><th>verdicts</th><th>tests</th></tr></thead><tbody>{rows}</tbody></table>")
    return text, {"theory": c}

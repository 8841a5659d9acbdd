"""Text for people: a trial as a small table, and library messages in the words of the command line."""

from __future__ import annotations

import math
import re

# A parameter field (as the library's messages name it) and the option the user typed for it.
FIELD_OPTIONS = {
    "phi1_deg": "--phi1", "phi2_deg": "--phi2", "k_ratio": "--k-ratio", "r": "--r", "xc": "--xc", "mu": "--mu",
    "phi_step_deg": "--phi-step", "xc_step": "--xc-step", "k_ratios": "--k-ratio", "radii": "--r",
}
_OWNER = r"(?:FingerDesign|GraspObject|Scenario|SweepGrid)\."
_FIELD = re.compile(r"(?<![\w-])(?:" + _OWNER + r")?(" + "|".join(sorted(FIELD_OPTIONS, key=len, reverse=True))
                    + r")(?=\W|$)")


def option_words(message: str) -> str:
    """A parameter check's message with each field named as its command-line option.

    'FingerDesign.phi1_deg + phi2_deg=105.0 is out of range; valid: phi1_deg + phi2_deg <= 90' becomes
    '--phi1 + --phi2 = 105 is out of range; valid: --phi1 + --phi2 <= 90 deg'. Only messages that name a
    parameter class's field are rewritten: other messages may use these words in their own sense.
    """
    if not re.search(_OWNER, message):
        return message
    text = _FIELD.sub(lambda m: FIELD_OPTIONS[m.group(1)], message)
    text = re.sub(r"(--[\w-]+)=([-\d.eE+]+)", lambda m: f"{m.group(1)} = {float(m.group(2)):g}", text)
    return re.sub(r"(--phi\d[^;]*<= 90)(?! deg)", r"\1 deg", text)


def _number(value: float, digits: int) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def _contacts(finger) -> str:
    return ", ".join(f"{c.site.value} {c.beta_deg:.0f}" for c in finger.contacts) or "-"


def _rows(result) -> list[list[str]]:
    header = ["finger", "outcome", "first contact", "travel [l]", "theta1 [deg]", "theta2 [deg]", "snaps",
              "contacts (beta [deg])"]
    rows = [header]
    for f in (result.right, result.left):
        outcome = f.outcome(result.reading)
        rows.append([f.finger.value, outcome.value if outcome is not None else "error", f.first_contact.value,
                     _number(f.travel, 3), _number(math.degrees(f.theta1), 1), _number(math.degrees(f.theta2), 1),
                     str(len(f.snaps)), _contacts(f)])
    return rows


def _aligned(rows: list[list[str]]) -> list[str]:
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    numeric = {3, 4, 5, 6}
    return ["  ".join(cell.rjust(w) if i in numeric else cell.ljust(w) for i, (cell, w) in enumerate(zip(r, widths)))
            .rstrip() for r in rows]


def trial_text(result) -> str:
    """One trial for a terminal: what was run, both fingers as a table, the trial's outcome and any message."""
    d, o, s = result.design, result.obj, result.scenario
    outcome, deciding = result.outcome, result.deciding
    lines = [
        f"{result.backend}: phi1 {d.phi1_deg:g} deg, phi2 {d.phi2_deg:g} deg, k1/k2 {d.k_ratio:g}; "
        f"object r {o.r:g} l at xc {o.xc:g} l; mu {s.mu:g}",
        f"reading: closure {result.reading.name}, link1_policy {s.link1_policy.value}, "
        f"fingers {result.fingers.value}, jam_rule {s.jam_rule.value}",
        "",
        *_aligned(_rows(result)),
        "",
        f"trial: {outcome.value if outcome is not None else 'error'} (decided by the {deciding.finger.value} finger)",
    ]
    lines += [f"{f.finger.value}: {f.message}" for f in (result.right, result.left) if f.message]
    return "\n".join(lines)


def xcmax_text(out: dict) -> str:
    """The xcmax command's result as aligned lines."""
    xc = "none (no xc succeeds)" if out["xc_max"] is None else f"{out['xc_max']:g} l"
    pairs = [("backend", out["backend"]), ("(xc)max", xc), ("beyond it", str(out["outcome_beyond"])),
             ("reading", f"closure {out['closure']}, link1_policy {out['link1_policy']}, fingers {out['fingers']}"),
             ("trials", str(out["trials"]))]
    width = max(len(k) for k, _ in pairs)
    return "\n".join(f"{k.ljust(width)}  {v}" for k, v in pairs)

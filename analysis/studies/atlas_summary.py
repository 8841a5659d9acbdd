"""The atlas as numbers: each entry's count, designs, mechanism, experiment and share moved, the totals the issue's
targets are stated in, and the engine-error finding (``atlas.json`` and the report's ``atlas`` entry)."""

from __future__ import annotations

from compliant_grasp.analysis.evaluation.atlas import MECHANISMS, Entry

EXPLAINED = 0.5  # an experiment explains an entry when it moves at least this share of it
TARGET_SHARE = 0.9  # of the disagreeing non-degenerate trials, in entries an experiment explains
LISTED_DESIGNS = 8
# where an experiment that moves the engine to the analytic outcome shows the analytic reference is the idealisation
IDEALISATIONS = {"knee_singularity": "a sharp knee (the line model's force through joint 2, unbounded at the knee)",
                 "capsule_cap": "a point tip (the line model's tip, against the engine's rolling end cap)",
                 "tip_pass": "a point tip (the object passes it, where the engine's end cap holds it)"}


def _shares(levels: list[dict], toward: bool) -> list[float]:
    return [lv["share_moved"] for lv in levels if lv["toward"] is toward and lv["share_moved"] is not None]


def _control_share(control: dict | None) -> float:
    return control["moved"] / control["run"] if control and control["run"] else 0.0


def entry_json(e: Entry, experiment: dict) -> dict:
    """One atlas entry: the class, the mechanism, the experiment's levels and the share its predicted direction
    moves (``share_moved``: the best such level), the other direction's (``control_share``), and the flags."""
    levels = experiment["levels"]
    toward, away = _shares(levels, True), _shares(levels, False)
    share = max(toward) if toward else None
    # of the predicted levels that move the most, the one that moves the fewest agreeing controls
    tied = [lv for lv in levels if lv["toward"] and share is not None and lv["share_moved"] == share]
    ctl = min((lv.get("control") for lv in tied), key=_control_share, default=None)
    run = sum(lv["run"] for lv in levels)
    moved_any = sum(lv["moved"] for lv in levels)
    steps = sum(lv["engine_substeps"] + lv.get("control", {}).get("engine_substeps", 0) for lv in levels)
    wall = sum(lv["engine_wall_s"] + lv.get("control", {}).get("engine_wall_s", 0) for lv in levels)
    return {"name": e.name, "stratum": e.stratum, "degenerate": e.degenerate, "analytic": e.analytic,
            "engine": e.engine, "mechanism": e.mechanism, "mechanism_text": MECHANISMS[e.mechanism],
            "count": e.count, "designs": len(e.designs),
            "designs_listed": [list(c) for c in e.designs[:LISTED_DESIGNS]],
            "sample_size": experiment["sample_size"], "experiment": [lv["level"] for lv in levels],
            "levels": levels, "note": experiment.get("note"), "share_moved": share,
            "control_share": max(away) if away else None,
            # the agreeing control trials the best predicted level moves (engine levels only)
            "controls_moved_share": ctl["moved"] / ctl["run"] if ctl and ctl["run"] else None,
            "explained": share is not None and share >= EXPLAINED,
            # the other direction moves as many: the outcome tips either way (a race), the direction is not shown
            "fragile": share is not None and bool(away) and max(away) >= max(share, EXPLAINED),
            "unexplained": run > 0 and moved_any == 0, "complete": all(lv["run"] == lv["trials"] for lv in levels),
            "engine_substeps": steps, "engine_wall_s": round(wall, 3)}


def _error_finding(rows: list[dict]) -> dict | None:
    """The engine errors' finding: per change, the share of errors it removes and the agreeing controls it moves;
    the changes that remove every sampled error and move no control."""
    errors = [r for r in rows if r["mechanism"] == "engine_error"]
    if not errors:
        return None
    by_level: dict[str, dict] = {}
    for r in errors:
        for lv in r["levels"]:
            b = by_level.setdefault(lv["level"], {"level": lv["level"], "errors_run": 0, "removed": 0,
                                                  "agree_with_analytic": 0, "controls_run": 0,
                                                  "controls_moved": 0})
            b["errors_run"] += lv["run"]
            b["removed"] += lv["moved"]
            b["agree_with_analytic"] += lv["agree_with_analytic"]
            b["controls_run"] += lv["control"]["run"]
            b["controls_moved"] += lv["control"]["moved"]
    levels = list(by_level.values())
    clean = [b["level"] for b in levels if b["errors_run"] and b["removed"] == b["errors_run"]
             and b["controls_moved"] == 0]
    return {"errors": sum(r["count"] for r in errors), "mechanism": MECHANISMS["engine_error"], "levels": levels,
            "removes_all_moves_nothing": clean}


def atlas_json(entries: list[Entry], experiments: dict[str, dict], simulated: int = 0) -> dict:
    """The whole atlas: entries largest first, the totals, the targets, the engine-error finding."""
    rows = [entry_json(e, experiments[e.name]) for e in entries]
    nd = [r for r in rows if not r["degenerate"]]
    nd_total = sum(r["count"] for r in nd)
    nd_explained = sum(r["count"] for r in nd if r["explained"])
    classes: dict[tuple, int] = {}
    for r in rows:
        key = (r["stratum"], r["analytic"], r["engine"])
        classes[key] = classes.get(key, 0) + r["count"]
    big = [k for k, n in classes.items() if n > 10]
    idealised = [{"mechanism": r["mechanism"], "entry": r["name"], "idealisation": IDEALISATIONS[r["mechanism"]],
                  "share_moved": r["share_moved"]} for r in rows if r["mechanism"] in IDEALISATIONS and r["explained"]]
    return {
        "entries": rows,
        "disagreeing_trials": sum(r["count"] for r in rows),
        "disagreeing_non_degenerate": nd_total,
        "classes": len(classes), "classes_over_10": len(big),
        "classes_over_10_with_experiment": sum(1 for k in big if any(
            (r["stratum"], r["analytic"], r["engine"]) == k and r["levels"] for r in rows)),
        "non_degenerate_in_explained_entries": nd_explained,
        "share_non_degenerate_explained": nd_explained / nd_total if nd_total else None,
        "target_share": TARGET_SHARE, "explained_at": EXPLAINED,
        "target_met": (nd_explained / nd_total >= TARGET_SHARE) if nd_total else None,
        "unexplained": [r["name"] for r in rows if r["unexplained"]],
        "fragile": [r["name"] for r in rows if r["fragile"]],
        "not_run": [r["name"] for r in rows if not r["complete"]],
        "idealisations": idealised,
        "engine_errors": _error_finding(rows),
        "engine_substeps": sum(r["engine_substeps"] for r in rows),
        "engine_wall_s": round(sum(r["engine_wall_s"] for r in rows), 3),
        "simulated_this_run": simulated,
    }


def table_lines(atlas: dict) -> list[str]:
    """The atlas as text lines (the command's table): entry, count, designs, sample, share moved, flags."""
    out = [f"{'entry':<78} {'count':>6} {'designs':>7} {'sample':>6} {'moved':>6} {'control':>7} {'agreeing':>8}  flag"]
    for r in atlas["entries"]:
        flag = "unexplained" if r["unexplained"] else ("explained" if r["explained"] else "partly")
        flag += ", fragile" if r["fragile"] else ""
        if not r["complete"]:
            flag += " (not all run)"
        out.append(f"{r['name']:<78} {r['count']:>6} {r['designs']:>7} {r['sample_size']:>6} "
                   f"{_pct(r['share_moved']):>6} {_pct(r['control_share']):>7} "
                   f"{_pct(r['controls_moved_share']):>8}  {flag}")
    share = atlas["share_non_degenerate_explained"]
    out.append("non-degenerate disagreeing trials in explained entries: "
               f"{atlas['non_degenerate_in_explained_entries']} of {atlas['disagreeing_non_degenerate']} "
               f"({_pct(share)}; target {_pct(atlas['target_share'])})")
    out.append(f"engine cost of the experiments: {atlas['engine_substeps']:.3g} substeps, "
               f"{atlas['engine_wall_s']:.1f} s wall (as run); simulated in this run: {atlas['simulated_this_run']}")
    return out


def _pct(v) -> str:
    return "-" if v is None else f"{100 * v:.0f} %"

"""The command line's text for people: trial tables, help with defaults, the version, errors in option words."""

import argparse
import re

import pytest

from compliant_grasp.analysis import solver
from compliant_grasp.analysis.cli import main
from compliant_grasp.analysis.cli.parser import build_parser
from compliant_grasp.analysis.cli.tables import option_words
from compliant_grasp.models import FingerDesign, Scenario, package_version
from compliant_grasp.sim import api as engine_api

PYTHON_REPR = re.compile(r"\{'|\[\{|<\w+\.\w+: |\w+\(\w+=|\d\.\d{5,}")


def _run(argv, capsys):
    rc = main(argv)
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_trial_prints_both_fingers_as_a_table_with_units(capsys):
    rc, out, _ = _run(["trial", "--phi1", "25", "--phi2", "45", "--k-ratio", "0.1", "--r", "0.9", "--xc", "0.4"], capsys)
    assert rc == 0
    assert not PYTHON_REPR.search(out), out
    lines = out.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("finger"))
    assert all(u in lines[header] for u in ("travel [l]", "theta1 [deg]", "theta2 [deg]"))
    right, left = lines[header + 1].split(), lines[header + 2].split()
    assert (right[0], left[0]) == ("right", "left") and right[1] == "success"
    assert lines[header + 1].index(right[3]) + len(right[3]) == lines[header].index("travel [l]") + len("travel [l]")
    assert "trial: success (decided by the right finger)" in out


def test_a_finger_on_the_face_says_why_it_ends_without_contact(capsys):
    """phi1 = 0: the object touches link 1 lying on the face, which deflects nothing; the table says so."""
    rc, out, _ = _run(["trial", "--phi1", "0", "--phi2", "45", "--r", "0.9", "--xc", "0.4"], capsys)
    assert "no_contact  link1" in out and "lies on it (phi1 = 0): nothing deflects" in out


def test_json_keeps_full_precision(capsys):
    import json
    _, out, _ = _run(["trial", "--phi1", "25", "--phi2", "45", "--k-ratio", "0.1", "--r", "0.9", "--xc", "0.4",
                      "--json"], capsys)
    travel = json.loads(out)["travel"]
    assert travel != round(travel, 3)


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"compliant-grasp {package_version()}"


def _subparsers():
    parser = build_parser()
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


@pytest.mark.parametrize("name", sorted(_subparsers()))
def test_every_option_has_help_that_shows_its_default(name):
    sub = _subparsers()[name]
    assert "(default: " in sub.format_help()
    for action in sub._actions:
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            continue
        assert action.help, (name, action.option_strings or action.dest)
        if action.option_strings and not action.required and action.default not in (None, False):
            shown = " ".join(sub._get_formatter()._expand_help(action).split())
            assert "default" in shown.lower(), (name, action.option_strings, shown)


def test_errors_name_the_options_typed(capsys):
    rc, _, err = _run(["xcmax", "--phi1", "60", "--phi2", "45", "--r", "0.9"], capsys)
    assert rc == 2 and "FingerDesign" not in err and "_deg" not in err
    assert "--phi1 + --phi2 = 105 is out of range; valid: --phi1 + --phi2 <= 90 deg" in err
    assert option_words("GraspObject.r=-1.0 is out of range; valid: r > 0") == "--r = -1 is out of range; valid: --r > 0"
    assert option_words("store r: no such table") == "store r: no such table"  # not a parameter's message


def test_the_engine_scan_reports_progress(monkeypatch):
    """xc_max calls progress after each batch with the values done and the scan's length (an upper bound)."""
    monkeypatch.setattr(engine_api.driver, "run_trials",
                        lambda specs, options: ([solver.run_trial(*spec)] for spec in specs))
    calls = []
    scan = engine_api.xc_max(FingerDesign(25, 45, 0.1), 0.9, Scenario(), progress=lambda d, n: calls.append((d, n)))
    assert scan.xc_max == 0.63
    assert [d for d, _ in calls] == list(range(8, len(scan.xcs) + 1, 8)) and len({n for _, n in calls}) == 1
    assert calls[-1][0] == len(scan.xcs) and calls[0][1] >= len(scan.xcs)

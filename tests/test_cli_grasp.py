"""``trial --grasp`` on the command line: bad grasp options get one line naming the flag and exit 2."""

import pytest

from compliant_grasp.analysis.cli import main

TRIAL = ["trial", "--phi1", "25", "--phi2", "45", "--k-ratio", "0.1", "--r", "0.9", "--xc", "0.3"]


@pytest.mark.parametrize("extra, text", [
    (["--backend", "engine", "--directions", "8"], "--directions=8 is out of range; valid: an integer in [12, 360]"),
    (["--backend", "engine", "--residual-grip", "2"], "--residual-grip=2.0 is out of range; valid: [0, 1]"),
    (["--backend", "engine", "--hold-distance", "-1"], "--hold-distance=-1.0 is out of range; valid: (0, 0.5]"),
    (["--backend", "analytic"], "--grasp needs --backend engine (got --backend analytic)"),
])
def test_bad_grasp_options_get_one_line_and_exit_2(capsys, extra, text):
    assert main(TRIAL + ["--grasp"] + extra) == 2
    err = capsys.readouterr().err
    assert err == f"compliant-grasp trial: error: {text}\n"

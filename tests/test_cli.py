"""The command-line contract: every subcommand parses, and bad input exits 2 with one line on stderr."""

import subprocess
import sys

import pytest

from compliant_grasp.analysis.cli.main import build_parser, main

def exit_code(argv):
    """main()'s status, whether argparse exits or main returns."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


DESIGN = ["--phi1", "25", "--phi2", "45", "--k-ratio", "0.1", "--r", "0.9"]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["trial", "--phi1", "50", "--phi2", "45", "--r", "0.9", "--xc", "0.1"], ["--phi1 + --phi2", "95", "<= 90 deg"]),
        (["trial", "--phi1", "-5", "--phi2", "45", "--r", "0.9", "--xc", "0.1"], ["--phi1", "-5", "0 <= angle <= 90"]),
        (["trial", *DESIGN[:4], "--k-ratio", "0", "--r", "0.9", "--xc", "0"], ["--k-ratio", "0", "0.001 <= value <= 1000"]),
        (["trial", *DESIGN[:6], "--r", "0", "--xc", "0"], ["--r", "0", "0.001 <= value <= 4 l"]),
        (["trial", *DESIGN, "--xc", "nan"], ["--xc", "nan", "-10 <= value <= 10 l"]),
        (["trial", *DESIGN, "--xc", "0.1", "--mu", "-1"], ["--mu", "-1", "0 <= value <= 10"]),
        (["trial", *DESIGN, "--xc", "0.1", "--closure", "beta_min=100"], ["beta_min", "100", "90"]),
        (["trial", *DESIGN, "--xc", "0.1", "--closure", "round"], ["closure", "two_point, equator"]),
        (["trial", *DESIGN, "--xc", "0.1", "--link1-policy", "grab"], ["link1_policy", "push, actuate"]),
        (["trial", *DESIGN, "--xc", "0.1", "--fingers", "one"], ["fingers", "independent, common_stop"]),
        (["trial", *DESIGN, "--xc", "0.1", "--backend", "bullet"], ["--backend", "analytic", "engine"]),
        (["xcmax", "--phi1", "60", "--phi2", "60", "--r", "0.5"], ["--phi1 + --phi2", "120"]),
        (["convergence", "--levels", "1"], ["levels", "1", "2 <= n <= 8"]),
        (["convergence", "--grid-step", "7"], ["--grid-step", "7", "divides 90"]),
        (["convergence", "--grid-step", "15", "--speeds", "0.2"], ["--speeds", "two or more"]),
        (["convergence", "--grid-step", "15", "--speeds", "0.2,0"], ["0.2,0", "0.001 <= value <= 10 l/s"]),
        (["convergence", "--grid-step", "15", "--timesteps", "0.005,0.5"], ["--timesteps", "0.5", "<= 0.1"]),
    ],
)
def test_bad_arguments_exit_2_with_one_line(argv, words, capsys):
    assert exit_code(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    for w in words:
        assert w in err


def test_every_contract_subcommand_exists():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    for name in ("model", "trial", "xcmax", "sweep", "report", "validate", "render", "bench"):
        assert name in sub.choices


def test_console_script_exits_2_on_bad_input():
    proc = subprocess.run(
        [sys.executable, "-m", "compliant_grasp.analysis.cli", "trial", "--phi1", "50", "--phi2", "45",
         "--r", "0.9", "--xc", "0.1"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "--phi1 + --phi2" in proc.stderr and proc.stderr.strip().count("\n") == 0

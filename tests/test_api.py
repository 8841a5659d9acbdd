"""The Python API: `import compliant_grasp` gives the version and the entry points, and the README's lines run."""

import contextlib
import io
import re
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np

import compliant_grasp as cg

README = Path(__file__).resolve().parents[1] / "README.md"


def _readme_python() -> str:
    (block,) = re.findall(r"^```python\n(.*?)^```", README.read_text(encoding="utf-8"), flags=re.MULTILINE | re.DOTALL)
    return block


def test_version_is_the_installed_distributions():
    assert cg.__version__ == version("compliant-grasp")
    assert set(cg.__all__) >= {"__version__", "trial", "xcmax", "sweep", "read_store"}


def test_importing_a_layer_loads_no_entry_point():
    """The entry points load on first use: importing compliant_grasp.models pulls in neither MuJoCo nor the store."""
    code = ("import sys, compliant_grasp.models; "
            "print(sorted(m for m in ('mujoco', 'compliant_grasp.entry', 'compliant_grasp.analysis.store') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_readme_lines_run_and_print_what_they_say(tmp_path, monkeypatch):
    """The README's Python block runs as shown; each result prints as one short line; the commented values hold."""
    monkeypatch.chdir(tmp_path)
    out, err = io.StringIO(), io.StringIO()
    names = {}
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        exec(compile(_readme_python(), "README.md", "exec"), names)
    printed = out.getvalue().splitlines()
    assert printed[0] == cg.__version__
    assert printed[1].startswith("Trial(analytic, 25/45 deg, k1/k2 0.1, r 0.9 l, xc 0.4 l: success;"), printed[1]
    assert printed[2] == "0.63"  # the README's comment: the paper's optimum design's (xc)max
    for result in (names["t"], names["s"]):
        assert "\n" not in repr(result) and len(repr(result)) < 160, repr(result)
    assert names["t"].outcome == "success" and names["s"].outcome_beyond == "deflection_limit"
    rows, arrays = names["rows"], names["arrays"]
    assert rows and all(r["backend"] == "analytic" for r in rows)
    assert len(arrays["xc"]) == len(rows) and arrays["xc"].dtype == np.float64
    assert [r["outcome"] for r in rows] == list(arrays["outcome"])


def test_sweep_and_read_store_agree_with_single_trials(tmp_path):
    """A stored trial reads back with the outcome a fresh trial of the same inputs gives; a rerun solves nothing."""
    store = tmp_path / "s.sqlite"
    first = cg.sweep(store, phi_step=45, k_ratios=(0.1,), radii=(0.9,), xc_step=0.2, backend="analytic",
                     stream=io.StringIO())
    again = cg.sweep(store, phi_step=45, k_ratios=(0.1,), radii=(0.9,), xc_step=0.2, backend="analytic",
                     stream=io.StringIO())
    assert first.trials_run > 0 and again.trials_run == 0 and "0 trials run" in repr(again)
    rows = cg.read_store(store)
    assert len(rows) == first.trials_run
    for row in rows[:: max(1, len(rows) // 5)]:
        fresh = cg.trial(row["phi1"], row["phi2"], row["k_ratio"], r=row["r"], xc=row["xc"])
        assert fresh.outcome == row["outcome"], row
    assert cg.read_store(store, backend="engine") == []
    assert set(cg.read_store(store, backend="engine", as_arrays=True)) == set(rows[0])

"""The committed samples (videos/samples/) are no older than the code that draws them, and the samples command
regenerates what it can with one call (the MJCF of models/xml/ has its own byte-for-byte test in test_mjcf.py)."""

import json
import subprocess
import sys

import pytest

from compliant_grasp.analysis.jobs.samples import ROOT, SAMPLES, make_samples, sidecar_path, source_hashes
from compliant_grasp.models import ParameterError

SAMPLES_DIR = ROOT / "videos" / "samples"

# Samples known to be older than their drawing code, with what regenerates them. Once one is regenerated its
# xfail turns into a pass, which strict=True reports as a failure until its entry is removed here.
KNOWN_STALE: dict[str, str] = {}  # a sample listed here (file -> how to remake it) is expected to be stale


def _params():
    for s in SAMPLES:
        marks = [pytest.mark.xfail(strict=True, reason=KNOWN_STALE[s.file])] if s.file in KNOWN_STALE else []
        yield pytest.param(s, id=s.file, marks=marks)


@pytest.mark.parametrize("sample", SAMPLES, ids=[s.file for s in SAMPLES])
def test_committed_sample_has_its_sidecar(sample):
    image = SAMPLES_DIR / sample.file
    assert image.is_file() and image.stat().st_size > 0, f"{sample.file} is missing"
    side = sidecar_path(image)
    assert side.is_file(), f"{side.name} is missing: rerun compliant-grasp samples"
    recorded = json.loads(side.read_text())
    assert recorded["file"] == sample.file and recorded["command"].startswith("compliant-grasp samples")
    assert set(recorded["sources"]) == set(sample.sources), "the sidecar names other sources than the sample's code"


@pytest.mark.parametrize("sample", list(_params()))
def test_committed_sample_is_not_older_than_its_drawing_code(sample):
    recorded = json.loads(sidecar_path(SAMPLES_DIR / sample.file).read_text())
    current = source_hashes(sample.sources)
    changed = sorted(f for f in current if recorded["sources"].get(f) != current[f])
    assert not changed, f"{sample.file} is older than {', '.join(changed)}: rerun `{recorded['command']}`"


def test_every_committed_sample_is_listed():
    """Every image under videos/samples/ is a listed sample with a sidecar, and nothing else lies there."""
    listed = {s.file for s in SAMPLES}
    files = {p.name for p in SAMPLES_DIR.iterdir()}
    assert files == listed | {f + ".json" for f in listed}


def test_a_changed_source_makes_the_sidecar_stale(tmp_path, monkeypatch):
    """The staleness check itself: a sidecar written for one source text no longer matches after an edit."""
    import compliant_grasp.analysis.jobs.samples as samples

    monkeypatch.setattr(samples, "ROOT", tmp_path)
    (tmp_path / "code.py").write_text("x = 1\n")
    before = samples.source_hashes(("code.py",))
    (tmp_path / "code.py").write_text("x = 2\n")
    assert samples.source_hashes(("code.py",)) != before


def test_samples_command_writes_the_mjcf_as_committed_and_leaves_figure4_without_a_store(tmp_path):
    out = subprocess.run([sys.executable, "-m", "compliant_grasp.analysis.cli", "samples", "--only", "mjcf,figure4",
                          "-o", str(tmp_path / "s"), "--xml-dir", str(tmp_path / "xml")],
                         capture_output=True, text=True, check=True)
    for name in ("paper_optimum.xml", "scene.xml"):
        assert (tmp_path / "xml" / name).read_text() == (ROOT / "models" / "xml" / name).read_text()
    assert "figure4: left as committed" in out.stdout
    assert not any((tmp_path / "s").iterdir())


@pytest.mark.parametrize("argv, needle", [(["--only", "gif,poster"], "--only=poster is not a sample; valid: "),
                                          (["--only", "figure4", "--figure4-store", "/no/such.sqlite"],
                                           "--figure4-store=/no/such.sqlite does not exist")])
def test_bad_samples_arguments_give_one_line_and_exit_2(tmp_path, argv, needle):
    r = subprocess.run([sys.executable, "-m", "compliant_grasp.analysis.cli", "samples", "-o", str(tmp_path / "s"),
                        "--xml-dir", str(tmp_path / "xml")] + argv, capture_output=True, text=True)
    assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr


def test_figure4_from_a_store_without_the_full_grid_is_refused(tmp_path):
    from compliant_grasp.analysis.store import ResultStore

    with ResultStore(tmp_path / "empty.sqlite"):
        pass
    with pytest.raises(ParameterError, match="holds no analytic trials on the full 5-deg grid"):
        make_samples(tmp_path / "s", tmp_path / "xml", only=("figure4",), figure4_store=tmp_path / "empty.sqlite")

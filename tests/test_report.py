"""The report end to end on a tiny grid of two stand-in backends: HTML parsed, every referenced file present."""

import json
from html.parser import HTMLParser

import pytest

from compliant_grasp.models import Scenario, SweepGrid
from compliant_grasp.analysis.report.build import build_report
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.runs import run_sweep

from fake_backend import fake_runner

TINY = SweepGrid(phi_step_deg=45.0, xc_step=0.05)


class _Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs, self.ids, self.tags, self.text = [], [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if tag == "img":
            self.refs.append(a["src"])
        if tag == "a" and not a.get("href", "").startswith(("http", "#")):
            self.refs.append(a["href"])
        if "id" in a:
            self.ids.append(a["id"])

    def handle_data(self, data):
        self.text.append(data)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    with ResultStore(tmp / "s.sqlite") as store:
        null = open("/dev/null", "w")
        for policy in ("push", "actuate"):
            run_sweep(TINY, fake_runner("analytic"), store, Scenario(link1_policy=policy), stream=null)
            run_sweep(TINY, fake_runner("engine", shift=0.03, chunk=4), store, Scenario(link1_policy=policy), stream=null)
        index = build_report(store, TINY, tmp / "report", rerun_overlays=False)
    return index


def test_html_parses_and_every_referenced_file_exists(report):
    parser = _Collect()
    parser.feed(report.read_text())
    assert parser.refs, "the report references no figures"
    for ref in parser.refs:
        assert (report.parent / ref).is_file(), ref
    for name in ("figure4_analytic", "figure4_engine", "figure4_difference", "figure5_analytic", "figure5_engine",
                 "figure6", "path_overlays", "threshold_curves"):
        assert f"{name}.png" in parser.refs or name == "threshold_curves", name
        assert (report.parent / f"{name}.svg").is_file() or name == "threshold_curves", name


def test_report_opens_with_the_verdict_and_has_every_section(report):
    parser = _Collect()
    parser.feed(report.read_text())
    assert parser.ids[:1] == ["verdict"]
    for section in ("agreement", "figures", "engine", "reading-study", "claims", "videos"):
        assert section in parser.ids
    text = " ".join(parser.text)
    assert "sub-grid (phi step 45 deg" in text and "two_point" in text and "equator" in text and "actuate" in text
    assert "Without the degenerate designs (phi1 = 0 or phi2 = 0)" in text


def test_summary_json_matches_the_store(report):
    summary = json.loads((report.parent / "summary.json").read_text())
    assert summary["confusion"]["matched_trials"] > 0
    counts = summary["confusion"]["counts"]
    assert sum(sum(row.values()) for row in counts.values()) == summary["confusion"]["matched_trials"]
    agree = summary["xc_max_agreement"]
    assert agree["designs_compared"] > 0 and 0.0 <= agree["share_within_0.02"] <= 1.0
    # the stand-in engine's workspace edge lies 0.03 further out: no design agrees within 0.02 where both succeed
    assert agree["share_within_0.01"] <= agree["share_within_0.02"] < 1.0
    # the second figure leaves the degenerate edges (phi1 = 0 or phi2 = 0) out, and only them
    nd, nd_conf = summary["xc_max_agreement_non_degenerate"], summary["confusion_non_degenerate"]
    assert 0 < nd["designs_compared"] < agree["designs_compared"]
    assert 0 < nd_conf["matched_trials"] < summary["confusion"]["matched_trials"]
    assert all(d["phi1_deg"] > 0 and d["phi2_deg"] > 0 for d in nd["largest_disagreements"])
    assert {c["id"] for c in summary["claims"]["analytic"]} >= {"max_independent_of_k", "near_optimum"}
    readings = {(r["backend"], r["closure"], r["link1_policy"], r["fingers"]) for r in summary["reading_study"]}
    assert ("analytic", "equator", "actuate", "common_stop") in readings
    assert all(f["caption"] for f in summary["figures"])

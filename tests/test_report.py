"""The report end to end on a tiny grid of two stand-in backends: HTML parsed, every referenced file present."""

import json
from html.parser import HTMLParser

import pytest

from compliant_grasp.models import JamRule, Scenario, SweepGrid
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
            run_sweep(TINY, fake_runner("engine", shift=0.03, chunk=4, snap_dt=0.002), store,
                      Scenario(link1_policy=policy), stream=null)
        run_sweep(TINY, fake_runner("analytic"), store, Scenario(jam_rule=JamRule.STOP), stream=null)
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


def test_strata_snap_and_jam_sections_render(report):
    parser = _Collect()
    parser.feed(report.read_text())
    ids = parser.ids
    for section in ("strata", "snaps", "jammed"):
        assert section in ids, section
    assert ids.index("agreement") < ids.index("strata") < ids.index("figures") < ids.index("snaps")
    for name in ("strata", "snap_decided_map", "snap_overlay"):
        assert f"{name}.png" in parser.refs and (report.parent / f"{name}.svg").is_file(), name
    text = " ".join(parser.text)
    assert "jam_rule=stop" in text and "jam_rule=snap" in text
    assert "jammed: no quasi-static state continues the path" in text  # the stand-in's stop-rule jam class


def test_summary_json_carries_strata_snaps_and_jams(report):
    summary = json.loads((report.parent / "summary.json").read_text())
    st = summary["strata"]
    assert [s["stratum"] for s in st["strata"]] == ["quasi_static", "snap", "degenerate"]
    assert sum(s["matched_trials"] for s in st["strata"]) == summary["confusion"]["matched_trials"]
    assert sum(s["designs_compared"] for s in st["strata"]) == summary["xc_max_agreement"]["designs_compared"]
    assert summary["verdict"]["headline"].startswith("MuJoCo ")
    snaps = summary["snaps"]
    by = {(c["backend"], c["jam_rule"]): c for c in snaps["counts"]}
    assert by[("analytic", "snap")]["snapped_pushes"] > 0 and by[("analytic", "stop")]["snapped_pushes"] == 0
    assert by[("engine", "snap")]["snapped_pushes"] > 0
    assert snaps["decided_by_a_snap"]["decided_by_a_snap"] > 0
    m = snaps["matched_pushes"]
    assert 0 < m["same_snap"] == m["snapped_both"]  # the stand-in engine snaps 0.002 l after the analytic one
    assert snaps["overlay"]
    jams = snaps["jammed_classes"]
    assert jams and all(j["backend"] == "analytic" and j["jam_rule"] == "stop" for j in jams)
    rules = {(r["backend"], r["jam_rule"]) for r in summary["reading_study"]}
    assert rules == {("analytic", "snap"), ("analytic", "stop"), ("engine", "snap")}
    assert all("xc_max_share_within_0.02" not in r for r in summary["reading_study"] if r["jam_rule"] == "stop")
    assert all("jam_rule" in f["caption"] for f in summary["figures"] if f["name"] != "convergence")

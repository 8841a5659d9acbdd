"""The report end to end on a tiny grid of two stand-in backends: HTML parsed, every referenced file present."""

import html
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
def report(tiny_report):
    return tiny_report


def test_html_parses_and_every_referenced_file_exists(report):
    parser = _Collect()
    parser.feed(report.read_text())
    assert parser.refs, "the report references no figures"
    for ref in parser.refs:
        assert (report.parent / ref.split("#")[0]).is_file(), ref
    for name in ("figure4", "figure4_difference", "figure5_analytic", "figure5_engine",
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
    # the stand-in engine snaps 0.002 l after the analytic one, landing in the same configuration and state
    assert 0 < m["travel_rule"]["same_snap"] == m["settled_rule"]["same_snap"] == m["snapped_both"]
    assert m["settled_rule"]["share"] == 1.0 and m["settled_rule"]["config_tolerance_deg"] > 0
    assert m["unseen_by_the_engine"]["snap_events"] >= 0
    assert snaps["overlay"]
    jams = snaps["jammed_classes"]
    assert jams and all(j["backend"] == "analytic" and j["jam_rule"] == "stop" for j in jams)
    rules = {(r["backend"], r["jam_rule"]) for r in summary["reading_study"]}
    assert rules == {("analytic", "snap"), ("analytic", "stop"), ("engine", "snap")}
    assert all("xc_max_share_within_0.02" not in r for r in summary["reading_study"] if r["jam_rule"] == "stop")
    assert all("jam_rule" in f["caption"] for f in summary["figures"] if f["name"] != "convergence")


def _tables(html_text):
    """[(header cells, number of body rows)] of every table of the page."""
    class T(HTMLParser):
        def __init__(self):
            super().__init__()
            self.tables, self.where, self.cell = [], None, None

        def handle_starttag(self, tag, attrs):
            if tag == "table":
                self.tables.append([[], 0])
            elif tag in ("thead", "tbody"):
                self.where = tag
            elif tag == "th":
                self.cell = []
            elif tag == "tr" and self.where == "tbody":
                self.tables[-1][1] += 1

        def handle_endtag(self, tag):
            if tag == "th":
                self.tables[-1][0].append("".join(self.cell).strip())
                self.cell = None

        def handle_data(self, data):
            if self.cell is not None:
                self.cell.append(data)

    t = T()
    t.feed(html_text)
    return t.tables


def test_reading_study_fits_the_page_with_short_claim_labels_and_a_legend(report):
    page = report.read_text()
    summary = json.loads((report.parent / "summary.json").read_text())
    ids = [c["id"] for c in summary["claims"]["analytic"]]
    tables = _tables(page)
    for headers, _ in tables:
        assert len(headers) <= 17, headers  # the widest table the 1200 px page body holds at its font size
        assert not set(ids) & set(headers), headers
    study = [h for h, _ in tables if "C1" in h]
    rules = {r["jam_rule"] for r in summary["reading_study"]}
    assert len(study) == len(rules) == 2  # one verdict table per jam rule
    for headers in study:
        assert [h for h in headers if h.startswith("C")] == [f"C{i + 1}" for i in range(len(ids))]
    for i, c in enumerate(summary["claims"]["analytic"]):
        assert f"<b>C{i + 1}</b> ({c['id']}): " in page  # the legend names each label's claim
        assert f"title='{html.escape(c['claim'])}'" in page  # and on hover


def test_claim_evidence_is_key_value_text_with_three_significant_digits():
    from compliant_grasp.analysis.report.sections import evidence_text

    text = evidence_text({"drop_percent": 0.09999999999999998, "k=0.1 (10, 25)": {"xc_max": 0.4000000001,
                          "outcome": "deflection_limit"}, "at": [(25.0, 45.0), (30.0, 45.0)], "n": 3,
                          "maxima": {0.1: {0.5: 0.9500000000000001, 0.9: 0.85}, 1.0: {0.5: 0.9}}})
    assert text.split("<br>") == ["drop_percent: 0.1", "k=0.1 (10, 25): xc_max: 0.4; outcome: deflection_limit",
                                  "at: ((25, 45), (30, 45))", "n: 3",
                                  "maxima: 0.1 (0.5: 0.95, 0.9: 0.85); 1 (0.5: 0.9)"]
    assert evidence_text({"x": 123456.0}) == "x: 1.23e+05"


def test_claims_table_shows_no_json_or_float_noise(report):
    page = report.read_text()
    claims = page[page.index("id='claims'"):]
    assert '{"' not in claims and "99999" not in claims and "00000000" not in claims


def test_nearest_grid_design_to_each_named_design():
    from compliant_grasp.analysis.report.collect import nearest_cell

    quick = SweepGrid(phi_step_deg=15.0, xc_step=0.05)
    assert nearest_cell(quick, (25.0, 45.0, 0.1, 0.9)) == (30.0, 45.0, 0.1, 0.9)
    assert nearest_cell(quick, (10.0, 25.0, 0.1, 0.9)) == (15.0, 30.0, 0.1, 0.9)
    assert nearest_cell(quick, (35.0, 45.0, 10.0, 0.9)) == (30.0, 45.0, 10.0, 0.9)
    assert nearest_cell(quick, (25.0, 45.0, 0.3, 0.2)) == (30.0, 45.0, 0.1, 0.1)  # log-nearest k1/k2
    assert nearest_cell(quick, (50.0, 45.0, 1.0, 0.5)) in {(45.0, 45.0, 1.0, 0.5), (45.0, 45.0, 1.0, 0.5)}
    paper = SweepGrid()
    for cell in ((25.0, 45.0, 0.1, 0.9), (10.0, 25.0, 0.1, 0.9), (35.0, 45.0, 10.0, 0.9)):
        assert nearest_cell(paper, cell) == cell  # on the paper's grid the named designs are themselves


def test_overlay_caption_counts_the_panels_drawn_and_engine_lines_sit_on_top(tmp_path):
    from compliant_grasp.analysis.report import figures
    from compliant_grasp.models import FingerDesign, GraspObject, Scenario
    from compliant_grasp.analysis import solver

    t = solver.run_trial(FingerDesign(30.0, 45.0, 0.1), GraspObject(0.9, 0.3), Scenario())
    cases = [{"title": "a", "analytic": t.right, "engine": t.right, "analytic_outcome": "x", "engine_outcome": "x"},
             {"title": "b", "analytic": t.right}, {"title": "empty"}]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    captured = {}
    save = figures._save

    def keep(fig, folder, name, caption):
        captured["axes"] = [ax for ax in fig.axes if ax.lines]
        return save(fig, folder, name, caption)

    figures._save = keep
    try:
        f = figures.path_overlays(cases, tmp_path, "overlays", "test")
    finally:
        figures._save = save
    assert "for 2 trials representative" in f.caption and (tmp_path / "overlays.png").is_file()
    assert len(captured["axes"]) == 2
    lines = captured["axes"][0].lines
    engine = [ln for ln in lines if "engine" in ln.get_label()]
    analytic = [ln for ln in lines if "analytic" in ln.get_label()]
    assert engine and analytic
    assert min(ln.get_zorder() for ln in engine) > max(ln.get_zorder() for ln in analytic)
    assert min(ln.get_linewidth() for ln in engine) > max(ln.get_linewidth() for ln in analytic)
    assert all(ln.get_marker() not in (None, "None", "") for ln in engine)
    plt.close("all")


def test_coarse_xc_step_makes_both_thresholds_one_step_and_the_page_says_so(report):
    from compliant_grasp.analysis.report.html_page import threshold_note

    summary = json.loads((report.parent / "summary.json").read_text())
    agree = summary["xc_max_agreement"]
    # TINY's xc step 0.05: (xc)max values differ by whole steps, so within 0.01 and within 0.02 are one set
    assert agree["within_0.01"] == agree["within_0.02"]
    assert "both thresholds count the same designs" in report.read_text()
    assert threshold_note(SweepGrid(xc_step=0.01)) == "" and threshold_note(SweepGrid(xc_step=0.02)) == ""
    assert threshold_note(SweepGrid(xc_step=0.025))


def test_figure6_caption_names_the_grid_design_it_draws(report):
    summary = json.loads((report.parent / "summary.json").read_text())
    fig6 = next(f for f in summary["figures"] if f["name"] == "figure6")
    # TINY (phi step 45 deg) lacks (25, 45): the nearest grid design is (45, 45)
    assert "nearest to the paper's near-optimum (25, 45)" in fig6["caption"]
    assert "phi1 = 45, phi2 = 45" in fig6["caption"]
    assert ("at its (xc)max" in fig6["caption"]) != ("rest pose only" in fig6["caption"])

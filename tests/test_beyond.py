"""The beyond-the-paper report sections: from the studies' saved JSON, every figure they reference is written."""

import re
from html.parser import HTMLParser

from compliant_grasp.analysis.report.beyond import beyond_sections
from compliant_grasp.analysis.studies.optimum import OptimumSettings, optimum_study, write_studies
from compliant_grasp.analysis.studies.sensitivity import Subset, sensitivity
from compliant_grasp.analysis.store import ResultStore
from compliant_grasp.analysis.studies.friction_width import friction_study, width_study, write_json
from compliant_grasp.models import SweepGrid

TINY = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.05)
NULL = open("/dev/null", "w")


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.refs.append(a["src"])
        if tag == "a" and a.get("href", "").endswith(".svg"):
            self.refs.append(a["href"])


def test_sections_name_missing_studies(tmp_path):
    html, summary, figs = beyond_sections(tmp_path / "results.sqlite", tmp_path / "report")
    assert summary == {} and figs == []
    for command in ("compliant-grasp sensitivity", "compliant-grasp optimum", "compliant-grasp study friction",
                    "compliant-grasp study width"):
        assert command in html


def test_sections_from_saved_studies(tmp_path):
    store_path = tmp_path / "results" / "results.sqlite"
    with ResultStore(store_path) as store:
        write_json(friction_study(store, TINY, (0.5,), stream=NULL), store_path.with_name("friction.json"))
        write_json(width_study(store, TINY, stream=NULL), store_path.with_name("width.json"))
        sub = Subset("tiny", ((25.0, 45.0),), (0.1,), (0.9,), window=0.03, creep_cases=1)
        write_json(sensitivity(store, sub, only_settings=["baseline", "timestep=0.005"], stream=NULL),
                   store_path.with_name("sensitivity.json"))
    cheap = OptimumSettings(grid_step_deg=30.0, refine_steps_deg=(15.0,), seeds=1, xc_tol=1e-2, maxfev=4)
    write_studies([optimum_study((1.0,), (0.5,), settings=cheap, engine=False, stream=NULL)],
                  store_path.with_name("optimum.json"))
    out = tmp_path / "report"
    html, summary, figs = beyond_sections(store_path, out)
    assert set(summary) == {"sensitivity", "optimum", "friction", "width"}
    assert summary["sensitivity"]["recommended"] in {"baseline", "timestep=0.005"}
    parser = _Refs()
    parser.feed(html)
    assert len(parser.refs) == 2 * len(figs) == 8
    for ref in parser.refs:
        assert (out / ref).stat().st_size > 1000
    assert "Recommended setting" in html and "Not run yet" not in html
    assert re.search(r"closure=two_point", html)

"""The report's words: the first screen's rule and sentences, citation links, engine options with units."""

import dataclasses
import types

from compliant_grasp.analysis.evaluation import GOOD_OUTCOMES, GOOD_XC, Stratum, reproduced
from compliant_grasp.analysis.report.citations import PROBLEM_MD, link_citations, write_problem_page
from compliant_grasp.analysis.report.engine_table import OPTION_MEANINGS, engine_options_html
from compliant_grasp.analysis.report.first_screen import _stratum_sentence, optimum_sentence, rule_sentence
from compliant_grasp.analysis.report.sections import table
from compliant_grasp.models import PAPER_GRID, QUICK_GRID, EngineOptions


def test_the_rule_is_stated_with_the_thresholds_it_applies():
    assert f"{100 * GOOD_OUTCOMES:.0f} %" in rule_sentence() and f"{100 * GOOD_XC:.0f} %" in rule_sentence()
    passing = Stratum("snap", matched=1000, agreeing=959, designs=100, within_001=90, within_002=95)
    failing = dataclasses.replace(passing, agreeing=940)  # 94.0 % of outcomes: below the rule
    assert reproduced(passing) and not reproduced(failing)
    assert "95.9 % of 1,000 matched trials" in _stratum_sentence(passing)
    assert _stratum_sentence(passing).endswith("<b>reproduced</b>.</li>")
    assert _stratum_sentence(failing).endswith("<b>not reproduced</b>.</li>")


def test_the_paper_optimum_is_named_or_said_to_be_off_the_grid():
    quick = types.SimpleNamespace(grid=QUICK_GRID, default={})
    assert "is not on this grid (25 deg not on its phi step of 15 deg)" in optimum_sentence(quick)
    cell = types.SimpleNamespace(xc_max=0.63, complete=True)
    ws = types.SimpleNamespace(cells={(25.0, 45.0, 0.1, 0.9): cell})
    full = types.SimpleNamespace(grid=PAPER_GRID, default={"analytic": ws, "engine": ws})
    assert "analytic 0.63 l, engine 0.63 l; the paper gives about 0.45 l" in optimum_sentence(full)


def test_citations_link_to_the_shipped_problem_page(tmp_path):
    page = ("<p>see problem.md section 2.4 and problem.md section 2 item 5</p>"
            "<img alt='problem.md section 3'><a href='x'>problem.md section 6</a>")
    linked = link_citations(page)
    assert '<a href="problem.html#section-2-4">problem.md section 2.4</a>' in linked
    assert '<a href="problem.html#section-2-5">problem.md section 2 item 5</a>' in linked
    assert "alt='problem.md section 3'" in linked and "<a href='x'>problem.md section 6</a>" in linked
    assert write_problem_page(tmp_path) is PROBLEM_MD.is_file()
    if PROBLEM_MD.is_file():
        text = (tmp_path / "problem.html").read_text()
        assert '<a id="section-2-4"></a>' in text and '<a id="section-6-9"></a>' in text


def test_every_engine_option_has_a_unit_and_a_meaning():
    fields = {f.name for f in dataclasses.fields(EngineOptions)}
    assert fields <= set(OPTION_MEANINGS), fields - set(OPTION_MEANINGS)
    html = engine_options_html({"solimp": [0.99, 0.9999, 0.001, 0.5, 2.0], "timestep": 0.0025})
    assert "0.99, 0.9999, 0.001, 0.5, 2" in html and "[0.99" not in html and "simulation time step" in html


def test_tables_scroll_inside_their_column_and_counts_have_one_format():
    html = table(["a", "b"], [[7093, "x"]])
    assert html.startswith('<div class="scroll"><table') and '<td class="num">7,093</td>' in html

"""The benches' figures: the engine bench's plain-loop sample, the analytic bench, validate's engine rates."""

import io

import pytest

from compliant_grasp.analysis.jobs.validate import engine_rates
from compliant_grasp.analysis.runs import SweepSummary
from compliant_grasp.analysis.studies.analytic_bench import bench_analytic, kernel_pass, sweep_specs
from compliant_grasp.models import EngineOptions, Scenario, SweepGrid
from compliant_grasp.sim.bench import PLAIN_SAMPLE, bench_specs, plain_sample, raw_full_batch_substeps
from compliant_grasp.sim.driver import _pushes_of

ENGINE = EngineOptions()


def test_the_plain_loop_sample_is_the_same_trials_every_run_spread_over_the_pushing_trials():
    specs = bench_specs()
    sample = plain_sample(specs, ENGINE)
    assert sample == plain_sample(bench_specs(), ENGINE) and len(sample) == PLAIN_SAMPLE
    pushing = [s for t, s in enumerate(specs) if _pushes_of(t, s, ENGINE)[0]]
    assert len(pushing) > 10 * PLAIN_SAMPLE
    at = [pushing.index(s) for s in sample]
    assert at[0] == 0 and at[-1] == len(pushing) - 1 and at == sorted(set(at))
    gaps = [b - a for a, b in zip(at, at[1:])]
    assert max(gaps) - min(gaps) <= 1  # evenly spaced
    assert plain_sample(specs[:5], ENGINE) == [s for t, s in enumerate(specs[:5]) if _pushes_of(t, s, ENGINE)[0]]


def test_the_analytic_bench_sets_the_sweep_against_the_kernel_on_the_same_trials():
    grid = SweepGrid(phi_step_deg=45.0, k_ratios=(1.0,), radii=(0.5,), xc_step=0.1)
    n = len(sweep_specs(grid, Scenario()))
    solved, seconds, cpu = kernel_pass(sweep_specs(grid, Scenario()), 1)
    assert solved == n and seconds > 0 and cpu > 0
    out = bench_analytic(grid, workers=1)
    assert out["trials"] == n == out["sweep_trials_run"] == out["sweep_rows_stored"] and out["sweep_errors"] == 0
    assert out["kernel_trials_per_s"] == pytest.approx(sum(out["kernel_trials_per_s_before_after"]) / 2)
    assert out["sweep_over_kernel"] == pytest.approx(out["sweep_trials_per_s"] / out["kernel_trials_per_s"])
    assert out["sweep_trials_per_s"] == pytest.approx(n / out["sweep_seconds"])
    assert 0 < out["sweep_main_cpu_over_wall"] and out["sweep_workers_cpu_s"] > 0


def _engine_pass(policy, substeps, trials, wall_s, note=""):
    return SweepSummary("engine", policy, 1, trials_run=trials, wall_s=wall_s, substeps=substeps, batch_full=0.5,
                        note=note)


def test_validate_sets_every_engine_pass_against_one_raw_measurement_on_lines_of_their_own():
    per_sim = 3
    cost = raw_full_batch_substeps(per_sim, ENGINE)
    passes = [_engine_pass("push", cost * per_sim, cost, 2.0), _engine_pass("actuate", cost, cost, 4.0),
              _engine_pass("push", cost // 2, cost // 6, 1.0, "named designs")]
    analytic = SweepSummary("analytic", "push", 1, trials_run=10, wall_s=1.0)
    out = io.StringIO()
    raw = engine_rates([analytic, *passes], out)
    lines = out.getvalue().splitlines()
    assert raw > 0 and lines[0].startswith("raw Batch.step on a full batch:") and len(lines) == 4
    for s, line in zip(passes, lines[1:]):
        assert s.rate_vs_raw == pytest.approx(s.substeps / s.wall_s / raw)
        assert line == s.rate_line() and line.endswith(f"{s.rate_vs_raw:.2f} of raw Batch.step")
        assert f"{s.rate_vs_raw:.2f} of raw Batch.step" in s.line()
    assert analytic.rate_vs_raw is None


def test_validate_says_when_the_raw_measurement_would_outweigh_the_engine_passes():
    small = _engine_pass("push", 1000, 100, 1.0)
    out = io.StringIO()
    assert engine_rates([small], out) is None and small.rate_vs_raw is None
    assert out.getvalue().startswith("engine rates against raw Batch.step not measured")

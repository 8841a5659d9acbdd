"""The grasp video (problem.md section 8): push, close and hold, the disturbance drawn red; render --grasp."""

import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.models import FingerDesign, GraspObject, GraspOptions, ParameterError, Scenario
from compliant_grasp.videos import render_grasp
from compliant_grasp.videos.grasp_video import PHASE_SHARES

W, H, FPS, SECONDS = 320, 240, 10, 2.0
QUICK = GraspOptions(max_force=2.0, close_time=3.0)  # a short hold: the video, not the strength, is tested


def _red(frame) -> int:
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    return int(((r > 150) & (g < 90) & (b < 90)).sum())


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    path = tmp_path_factory.mktemp("grasp") / "wrap.mp4"
    out = render_grasp(FingerDesign(25, 45, 0.1), GraspObject(0.9, 0.3), path, Scenario(), grasp=QUICK,
                       width=W, height=H, fps=FPS, seconds=SECONDS)
    import imageio.v3 as iio

    return out, iio.imread(out.path)


def test_the_disturbance_arrow_shows_in_the_hold_only(clip):
    out, frames = clip
    n = int(round(SECONDS * FPS))
    push_close = int(PHASE_SHARES[0] * n) + int(PHASE_SHARES[1] * n)
    assert out.frames == n and len(frames) == n
    assert all(_red(f) == 0 for f in frames[:push_close])
    assert _red(frames[-1]) > 20  # the ramped force is largest in the last frame
    assert out.result.hold is not None


def test_a_push_that_never_touches_has_no_grasp_video(tmp_path):
    with pytest.raises(ParameterError, match="no grasp test to render"):
        render_grasp(FingerDesign(25, 45, 0.1), GraspObject(0.9, 3.5), tmp_path / "none.gif", Scenario(),
                     width=W, height=H, fps=FPS, seconds=SECONDS)


def test_render_grasp_cli_refuses_bad_grasp_options(tmp_path, capsys):
    rc = main(["render", "--grasp", "--phi1", "25", "--phi2", "45", "--r", "0.9", "--xc", "0.3",
               "-o", str(tmp_path / "x.gif"), "--directions", "400"])
    assert rc == 2
    assert "--directions=400 is out of range; valid: an integer in [12, 360]" in capsys.readouterr().err

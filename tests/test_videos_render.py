"""A short grasp clip rendered headless with both backends, decoded back and inspected; the render CLI."""

import numpy as np
import pytest

from compliant_grasp.analysis.cli.main import main
from compliant_grasp.models import EngineOptions, Scenario, right_finger_points
from compliant_grasp.videos import OPTIMUM, render_trial
from compliant_grasp.videos.camera import to_pixels
from compliant_grasp.videos.render import GHOST_RADIUS

W, H, FPS = 400, 300, 10
PUSH, HOLD = 12, 4  # frames: 1.2 s of push, 0.4 s on the outcome


def _is_ghost(rgb) -> bool:
    """Cyan over the backdrop or over the engine's navy finger: green and blue well above red."""
    r, g, b = (int(v) for v in rgb)
    return g - r > 45 and b - r > 45


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    design, obj = OPTIMUM
    path = tmp_path_factory.mktemp("clip") / "optimum.gif"
    return render_trial(design, obj, path, Scenario(), width=W, height=H, fps=FPS, seconds=PUSH / FPS,
                        hold_seconds=HOLD / FPS)


@pytest.fixture(scope="module")
def frames(clip):
    import imageio.v3 as iio

    return iio.imread(clip.path)


def test_clip_decodes_to_the_expected_frames(clip, frames):
    """The GIF keeps every push frame and stores the still hold as one frame lasting the hold."""
    from PIL import Image

    assert clip.frames == PUSH + HOLD
    assert frames.shape == (PUSH + 1, H, W, 3)
    with Image.open(clip.path) as gif:
        gif.seek(PUSH)
        assert gif.info["duration"] == pytest.approx(HOLD * 1000 / FPS, abs=1)


def test_frames_are_not_blank_and_the_grasper_moves(frames):
    below_caption = frames[:, H // 2:]
    assert below_caption.std(axis=(1, 2, 3)).min() > 10  # a drawn scene, not one flat colour
    assert np.abs(below_caption[0].astype(int) - below_caption[PUSH - 1]).mean() > 1.0


def _probes(clip, k):
    """Points inside frame k's right ghost capsules, just outside the object [l], shape (n, 2)."""
    obj = clip.engine.obj
    pts = clip.ghosts[k, 0]
    centre = np.array([obj.xc, pts[0, 1] + clip.heights[k]])
    px = clip.framing.height / H
    s = np.linspace(0.05, 0.95, 12)[:, None]
    out = []
    for p0, p1 in ((pts[0], pts[1]), (pts[1], pts[2])):
        u = (p1 - p0) / np.linalg.norm(p1 - p0)
        normal = np.array([-u[1], u[0]])
        along = p0 + s * (p1 - p0)
        side = np.sign((along - centre) @ normal)[:, None]  # away from the object's centre
        out.append(along + side * normal * 0.5 * GHOST_RADIUS)
    out = np.vstack(out)
    drawn_r = obj.r - EngineOptions().eps  # the engine's cylinder
    return out[np.linalg.norm(out - centre, axis=1) > drawn_r + 1.5 * px]


def test_the_ghost_is_where_the_analytic_finger_is(clip, frames):
    design, analytic = clip.analytic.design, clip.analytic.right
    # frames while the analytic finger still pushes (after its end its held pose may overlap the object)
    pushing = [k for k in range(PUSH) if 0.0 < analytic.first_contact_yc - clip.heights[k] < analytic.travel]
    assert len(pushing) >= 2
    for k in (pushing[len(pushing) // 2], pushing[-1]):
        yc = clip.heights[k]
        y = analytic.first_contact_yc - yc
        th1 = np.interp(y, analytic.path.y, analytic.path.th1) if y >= analytic.path.y[0] else 0.0
        th2 = np.interp(y, analytic.path.y, analytic.path.th2) if y >= analytic.path.y[0] else 0.0
        joint2, tip = right_finger_points(design, th1, th2)
        base = clip.ghosts[k, 0, 0]
        np.testing.assert_allclose(clip.ghosts[k, 0], np.array([[0.0, 0.0], joint2, tip]) + base, atol=1e-9)
        probes = _probes(clip, k)
        assert len(probes) >= 12
        hits = [_is_ghost(frames[k, int(row), int(col)]) for col, row in to_pixels(clip.framing, probes, W, H)]
        # contact dots and force arrows may cover a few probes
        assert np.mean(hits) >= 0.8, (k, hits)


def test_the_ghost_base_rides_on_the_advancing_grasper(clip):
    base_y = clip.ghosts[:PUSH, 0, 0, 1]
    # the base advances by the centre's fall in the grasper frame, frame by frame
    np.testing.assert_allclose(np.diff(base_y), -np.diff(clip.heights[:PUSH]), atol=1e-9)
    np.testing.assert_allclose(clip.ghosts[:, 0, 0, 0], 0.0, atol=1e-12)


def test_the_caption_changes_over_time(frames):
    band = frames[:, :40]
    assert np.abs(band[0].astype(int) - band[PUSH - 1]).sum() > 0  # travel and angles move
    assert np.abs(band[PUSH - 1].astype(int) - band[PUSH]).sum() > 0  # the outcome line appears
    np.testing.assert_array_equal(band[PUSH], band[-1])  # the hold is one still frame


def test_no_ghost_draws_no_ghost_and_skips_the_solver(clip, tmp_path):
    import imageio.v3 as iio

    design, obj = OPTIMUM
    plain = render_trial(design, obj, tmp_path / "plain.gif", Scenario(), width=W, height=H, fps=FPS,
                         seconds=PUSH / FPS, hold_seconds=0.0, ghost=False)
    assert plain.analytic is None and np.isnan(plain.ghosts).all()
    frames = iio.imread(plain.path)
    k = PUSH // 2
    hits = [_is_ghost(frames[k, int(row), int(col)]) for col, row in to_pixels(plain.framing, _probes(clip, k), W, H)]
    assert np.mean(hits) <= 0.1, hits


def test_cli_renders_an_mp4_of_the_requested_size(tmp_path, capsys):
    import imageio.v3 as iio

    out = tmp_path / "clip.mp4"
    rc = main(["render", "--phi1", "25", "--phi2", "45", "--k-ratio", "0.1", "--r", "0.9", "--xc", "0.3",
               "-o", str(out), "--width", "160", "--height", "120", "--fps", "10", "--seconds", "0.8"])
    assert rc == 0
    assert "18 frames 160x120" in capsys.readouterr().out  # 8 push frames + 1 s hold at 10 fps
    assert iio.imread(out).shape == (18, 120, 160, 3)


@pytest.mark.parametrize("argv, words", [
    (["--gl", "vulkan", "-o", "x.mp4"], ["--gl", "invalid choice", "egl", "osmesa"]),
    (["-o", "/proc/no/such/dir/clip.mp4"], ["cannot be written", "/proc/no/such/dir"]),
    (["-o", "clip.avi"], ["extension", ".mp4, .gif"]),
    (["-o", "clip.mp4", "--width", "161"], ["even"]),
    (["-o", "clip.mp4", "--width", "8"], ["--width", "16 <= px <= 4096"]),
])
def test_cli_bad_render_arguments_exit_2_with_one_line(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    design = ["--phi1", "25", "--phi2", "45", "--r", "0.9", "--xc", "0.3"]
    try:
        rc = main(["render", *design, *argv])
    except SystemExit as e:
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    for w in words:
        assert w in err


def test_cli_render_needs_the_design_unless_gallery(capsys):
    assert main(["render", "--phi1", "25", "-o", "x.mp4"]) == 2
    assert "--phi2, --r, --xc required unless --gallery" in capsys.readouterr().err

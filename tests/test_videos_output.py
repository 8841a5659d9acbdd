"""Caption burning, output-path checks and the MP4/GIF writer (decoded back with imageio)."""

import numpy as np
import pytest

from compliant_grasp.models import ParameterError
from compliant_grasp.videos.caption import Captioner
from compliant_grasp.videos.writer import check_output, write_video


def test_caption_changes_only_the_band_it_writes():
    frame = np.full((120, 200, 3), 200, dtype=np.uint8)
    cap = Captioner(200, 120)
    a = cap.burn(frame, ["y = 0.100"])
    b = cap.burn(frame, ["y = 0.200"])
    assert a.shape == frame.shape and a.dtype == np.uint8
    assert np.any(a != b)  # different text, different pixels
    rows = np.nonzero(np.any(a != frame, axis=(1, 2)))[0]
    assert rows.max() < 40  # one line at the top, the rest untouched
    np.testing.assert_array_equal(a[60:], frame[60:])
    np.testing.assert_array_equal(cap.burn(frame, ["y = 0.100"]), a)  # deterministic


def test_caption_rejects_a_frame_of_another_size():
    with pytest.raises(ValueError, match="expected"):
        Captioner(200, 120).burn(np.zeros((10, 10, 3), np.uint8), ["x"])


@pytest.mark.parametrize("ext", [".mp4", ".gif"])
def test_written_video_decodes_to_its_frames(tmp_path, ext):
    import imageio.v3 as iio

    frames = [np.full((48, 64, 3), (20 * i, 100, 255 - 20 * i), dtype=np.uint8) for i in range(6)]
    path = write_video(tmp_path / f"clip{ext}", frames, fps=10)
    back = iio.imread(path)
    assert back.shape == (6, 48, 64, 3)
    # lossy codecs: flat colours survive within a few levels
    np.testing.assert_allclose(back[:, 24, 32].astype(float), [f[24, 32] for f in frames], atol=12)


def test_check_output_names_the_problem(tmp_path):
    with pytest.raises(ParameterError, match="extension '.avi'; valid: .mp4, .gif"):
        check_output(tmp_path / "a.avi", 64, 48)
    with pytest.raises(ParameterError, match="needs both even"):
        check_output(tmp_path / "a.mp4", 65, 48)
    assert check_output(tmp_path / "a.gif", 65, 47) == tmp_path / "a.gif"
    assert check_output(tmp_path / "new" / "a.mp4", 64, 48).parent.is_dir()


def test_check_output_rejects_a_folder_under_a_file(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParameterError, match="cannot be created"):
        check_output(tmp_path / "file" / "a.mp4", 64, 48)


def test_caption_lines_too_long_are_cut_to_the_frame():
    frame = np.full((60, 100, 3), 120, dtype=np.uint8)
    cap = Captioner(100, 60)
    out = cap.burn(frame, ["x" * 200])
    text_cols = np.nonzero(np.any(out[:cap.band_height(1)] > 200, axis=(0, 2)))[0]
    assert text_cols.size and text_cols.max() < 100 - cap._pad // 2  # the text stops inside the padding

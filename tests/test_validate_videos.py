"""The main job's video step runs in a spawned child process and reports its failures instead of raising."""

import io

from compliant_grasp.analysis.jobs import report_videos
from compliant_grasp.models import QUICK_GRID


def test_a_failing_video_step_is_reported_from_the_child(tmp_path):
    broken = tmp_path / "results.sqlite"
    broken.write_text("not a database")
    stream = io.StringIO()
    clips = report_videos(broken, tmp_path / "report", QUICK_GRID, stream)
    assert clips["status"] == "failed"
    assert "is not an SQLite database" in clips["message"]  # the store refuses the file with one line
    assert stream.getvalue().startswith("videos failed: ")
    assert not (tmp_path / "report" / "videos").exists()


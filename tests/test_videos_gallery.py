"""Gallery example search and the contact sheet (no rendering: classifiers are given here)."""

import numpy as np

from compliant_grasp.models import FingerDesign, GraspObject, Outcome
from compliant_grasp.videos.gallery import CLASSES, candidates, contact_sheet, find_examples

POOL = [(FingerDesign(25.0, 45.0, 0.1), GraspObject(0.9, x / 10)) for x in range(10)]
BY_XC = {0: Outcome.SUCCESS, 1: Outcome.RELEASED, 2: Outcome.RELEASED, 3: Outcome.SUCCESS, 4: Outcome.NO_CONTACT}


def _analytic(design, obj):
    return BY_XC.get(round(obj.xc * 10), Outcome.DEFLECTION_LIMIT)


def test_first_trial_per_class_in_pool_order():
    found = find_examples(_analytic, pool=POOL)
    assert list(found) == [c for c in CLASSES if c in found]  # the gallery's class order
    assert found[Outcome.SUCCESS][1].xc == 0.0 and found[Outcome.RELEASED][1].xc == 0.1
    assert Outcome.JAMMED not in found and Outcome.INCOMPLETE_CLOSURE not in found


def test_engine_agreement_is_preferred_then_the_first_trial_after_tries():
    engine = {0.1: Outcome.JAMMED, 0.2: Outcome.RELEASED}  # disagrees on the first released trial only
    found = find_examples(_analytic, pool=POOL, confirm=lambda d, o: engine.get(o.xc, _analytic(d, o)))
    assert found[Outcome.RELEASED][1].xc == 0.2
    never = find_examples(_analytic, pool=POOL, confirm=lambda d, o: Outcome.JAMMED, tries=1)
    assert never[Outcome.RELEASED][1].xc == 0.1  # no agreement: the first analytic example


def test_candidates_start_with_the_largest_object_and_the_named_designs():
    first = next(iter(candidates()))
    assert first[1].r == 0.9 and (first[0].phi1_deg, first[0].phi2_deg) == (25.0, 45.0)


def test_contact_sheet_tiles_final_frames_in_order(tmp_path):
    import imageio.v3 as iio

    class _Entry:
        def __init__(self, value):
            self.rendered = type("R", (), {"final_frame": np.full((20, 30, 3), value, np.uint8)})()

    sheet = iio.imread(contact_sheet([_Entry(10), _Entry(20), _Entry(30), _Entry(40)], tmp_path / "s.png", columns=3))
    assert sheet.shape == (40, 90, 3)
    assert sheet[5, 5, 0] == 10 and sheet[5, 65, 0] == 30 and sheet[25, 5, 0] == 40 and sheet[25, 65, 0] == 255

"""The analytic kernel reproduces its pinned records bit for bit (tests/data/kernel_digest.json).

Every finger record of a sub-grid, under both jam rules and both link-1
policies, paths included, is digested by its bits; a change of any arithmetic
in the kernel (a reordered sum included) changes a digest. Where a change of
the results is intended, regenerate the fixture with
``python tests/data/make_kernel_digest.py`` and say why in the commit.
"""

import importlib.util
import json
import pathlib

DATA = pathlib.Path(__file__).parent / "data"


def _maker():
    spec = importlib.util.spec_from_file_location("make_kernel_digest", DATA / "make_kernel_digest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_finger_record_of_the_sub_grid_is_bit_identical_to_the_pinned_one():
    pinned = json.loads((DATA / "kernel_digest.json").read_text())["cells"]
    now = _maker().records()
    assert len(now) == len(pinned) == 240
    changed = [(cell, n) for (cell, n, d), (_, _, e) in zip(pinned, now) if d != e]
    assert [c for c, _, _ in now] == [c for c, _, _ in pinned]
    assert not changed, f"{len(changed)} cells changed, first: {changed[:5]}"
    assert sum(n for _, n, _ in pinned) * 2 > 8000  # finger records compared


def test_the_digest_sees_a_change_in_the_last_bit_of_one_path_value():
    maker = _maker()
    from compliant_grasp.analysis import solver
    from compliant_grasp.models import FingerDesign, FingerPath, Scenario
    import dataclasses
    import numpy as np

    f = solver.push_right(FingerDesign(30.0, 60.0, 0.1), 0.5, 0.6, Scenario())
    ft = f.path.ft.copy()
    ft[len(ft) // 2] = np.nextafter(ft[len(ft) // 2], np.inf)
    p = f.path
    g = dataclasses.replace(f, path=FingerPath(p.y, p.th1, p.th2, p.state, p.px, p.py, p.fn, ft))
    assert maker.digest(f) == maker.digest(dataclasses.replace(f))
    assert maker.digest(f) != maker.digest(g)

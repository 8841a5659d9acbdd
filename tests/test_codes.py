"""Both compiled backends write the code tables of models.codes, and both decode through them."""

import numpy as np
import pytest

from compliant_grasp.analysis.solver import kernel
from compliant_grasp.models import ContactSite, ContactState, Ending
from compliant_grasp.models.codes import (
    EndingCode, SiteCode, StateCode, ending_of, site_of, state_code, state_of, states_of,
)
from compliant_grasp.sim import detect


def test_every_vocabulary_has_exactly_one_code_each_way():
    assert [state_of(c) for c in StateCode] == list(ContactState)
    assert {site_of(c) for c in SiteCode} == set(ContactSite)
    assert {ending_of(c) for c in EndingCode} == set(Ending)
    assert all(state_of(state_code(s)) is s for s in ContactState)


@pytest.mark.parametrize("prefix, module", [("", kernel), ("_", detect)], ids=["kernel", "detect"])
def test_state_constants_of_the_compiled_code_equal_the_shared_codes(prefix, module):
    for code in StateCode:
        assert getattr(module, prefix + code.name) == code, (module.__name__, code.name)


def test_kernel_sites_and_endings_equal_the_shared_codes():
    for code in SiteCode:
        assert getattr(kernel, f"SITE_{code.name}") == code
    for code in EndingCode:
        assert getattr(kernel, f"END_{code.name}") == code


def test_engine_sites_and_endings_equal_the_shared_codes():
    for code in (SiteCode.LINK1, SiteCode.LINK2, SiteCode.TIP):
        assert getattr(detect, f"SITE_{code.name}") == code
    for code in EndingCode:
        assert getattr(detect, code.name) == code


def test_an_unknown_code_is_refused():
    with pytest.raises(ValueError):
        state_of(len(StateCode))


def test_a_path_of_codes_decodes_as_each_code_does():
    codes = [int(c) for c in StateCode] * 3
    assert states_of(codes) == tuple(state_of(c) for c in codes)
    assert states_of(np.array(codes, dtype=float)) == tuple(state_of(c) for c in codes)  # a float path column
    assert states_of([]) == ()
    for bad in ([len(StateCode)], [0, -1]):
        with pytest.raises(ValueError):
            states_of(bad)

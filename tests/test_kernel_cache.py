"""The compiled kernel's on-disk cache is keyed by the solver's code version, over every kernel module.

numba checks a cached function against its own file only; the kernel's
functions call each other across modules, so the cache folder is named by a
hash over all of them, and editing any one starts a fresh cache.
"""

import shutil

from compliant_grasp.analysis.solver import code_version, kernel
from compliant_grasp.analysis.solver.version import SOLVER


def test_editing_a_helper_module_changes_the_cache_key(tmp_path):
    copy = tmp_path / "solver"
    shutil.copytree(SOLVER, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert code_version(copy) == code_version()
    assert kernel.cache_dir(copy) == kernel.CACHE_DIR
    helper = copy / "kernel" / "geometry.py"
    helper.write_text(helper.read_text().replace("return (a + math.pi) % (2.0 * math.pi) - math.pi",
                                                 "return (a + math.pi) % (2.0 * math.pi) - math.pi  # edited"))
    assert code_version(copy) != code_version()
    assert kernel.cache_dir(copy) != kernel.CACHE_DIR
    assert kernel.cache_dir(copy).parent == kernel.CACHE_DIR.parent


def test_the_compiled_functions_cache_in_the_keyed_folder_and_only_they():
    import os

    from compliant_grasp.sim import detect

    assert kernel.CACHE_DIR.name == code_version()
    for fn in (kernel.push, kernel.flow, kernel.first_contact):
        assert fn._cache.cache_path.startswith(str(kernel.CACHE_DIR)), fn
    assert os.environ.get("NUMBA_CACHE_DIR") != str(kernel.CACHE_DIR)
    engine = [f for f in vars(detect).values() if hasattr(f, "_cache") and hasattr(f._cache, "cache_path")]
    assert engine and not any(f._cache.cache_path.startswith(str(kernel.CACHE_DIR)) for f in engine)

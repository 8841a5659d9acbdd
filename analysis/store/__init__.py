"""The persistent result store: one SQLite row per trial, keyed by everything its result depends on.

Public surface: :class:`ResultStore`, :class:`StoredTrial`, ``DEFAULT_PATH``,
:func:`options_text` and :func:`trial_key`.
"""

from .result_store import (
    DEFAULT_PATH, DEFAULT_PATH_POINTS, ResultStore, StoredTrial, options_text, pack_path, trial_key, unpack_path,
)

__all__ = ["DEFAULT_PATH", "DEFAULT_PATH_POINTS", "ResultStore", "StoredTrial", "options_text", "pack_path",
           "trial_key", "unpack_path"]

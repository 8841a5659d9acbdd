"""The persistent result store: one SQLite row per trial, keyed by everything its result depends on.

Public surface: :class:`ResultStore`, :class:`StoredTrial`, :class:`StoreError`, ``DEFAULT_PATH``,
:func:`options_text`, :func:`trial_key`, :func:`slim_trial` (paths as a store keeps them), and :func:`atomic_output` (every output file is written to a
temporary name and renamed).
"""

from compliant_grasp.models.atomic_file import atomic_output, write_text_atomic

from .result_store import (
    DEFAULT_PATH, DEFAULT_PATH_POINTS, SCHEMA, ResultStore, StoredTrial, StoreError, options_text, pack_path,
    slim_trial, trial_key, unpack_path,
)

__all__ = ["DEFAULT_PATH", "DEFAULT_PATH_POINTS", "SCHEMA", "ResultStore", "StoredTrial", "StoreError",
           "atomic_output", "options_text", "pack_path", "slim_trial", "trial_key", "unpack_path", "write_text_atomic"]

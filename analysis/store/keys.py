"""A stored trial's unique key: sha256 over the canonical JSON of every parameter, its options and version.

The key's text is the canonical JSON (sorted keys, no spaces) of {backend,
design, object, options, scenario, schema, version}; a sweep keys every trial
with a few designs and scenarios and one backend, options text and version, so
those parts are written once and cached (:func:`_part`, :func:`_string`), and
the object's part is the canonical JSON of its two numbers.
"""

from __future__ import annotations

import functools
import hashlib
import json

from compliant_grasp.models import FingerDesign, GraspObject, Scenario, package_version

SCHEMA = 4  # the store's schema (its PRAGMA user_version), part of every key


def _canonical(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def options_text(options: dict | None) -> str:
    """The backend options as stored: canonical JSON, or '' for a backend without options."""
    return "" if not options else _canonical(options)


def trial_key(backend: str, design: FingerDesign, obj: GraspObject, scenario: Scenario,
              options: dict | None = None, version: str | None = None) -> str:
    """The unique key of a trial: sha256 (first 128 bits, hex) over every parameter, the options and the version
    (see the module docstring)."""
    return _key(backend, design, obj, scenario, options_text(options), version or package_version())


def _key(backend: str, design: FingerDesign, obj: GraspObject, scenario: Scenario, options: str, version: str) -> str:
    """:func:`trial_key` of the options as stored (:func:`options_text`), its text written part by part."""
    text = (f'{{"backend":{_string(backend)},"design":{_part(design)},"object":{{"r":{_number(obj.r)},'
            f'"xc":{_number(obj.xc)}}},"options":{_string(options)},"scenario":{_part(scenario)},'
            f'"schema":{SCHEMA},"version":{_string(version)}}}')
    return hashlib.sha256(text.encode()).hexdigest()[:32]


_number = json.encoder.JSONEncoder(allow_nan=True).encode  # a float as json.dumps writes it


@functools.lru_cache(maxsize=4096)
def _part(params) -> str:
    """A design's or scenario's canonical JSON (they are frozen, so a cached text never goes stale)."""
    return _canonical(params.as_dict())


@functools.lru_cache(maxsize=256)
def _string(text: str) -> str:
    return json.dumps(text)

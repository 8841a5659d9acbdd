"""Checks every command passes before any work: its outputs can be written, and no option it was given is
left unused.

An output path (``-o``, ``--xml-dir``, ``--store-dir``) must be a non-empty
path whose file or folder can be created: the nearest folder that exists
takes a probe file (created and removed at once, so nothing is left). An
option the user gave that the command would not use (``study width --mu``,
``convergence --speeds`` without ``--grid-step``) is an error, never silently
ignored. Both raise :class:`ParameterError` (one line, exit 2).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from compliant_grasp.models import ParameterError

# (command, argument dest) -> "file" or "folder": the outputs a command writes ("-" for export is stdout).
OUTPUTS = {
    ("model", "output"): "file", ("render", "output"): "file", ("optimum", "output"): "file",
    ("sensitivity", "output"): "file", ("study", "output"): "file", ("convergence", "output"): "file",
    ("export", "output"): "file", ("report", "output"): "folder", ("validate", "output"): "folder",
    ("samples", "output"): "folder", ("samples", "xml_dir"): "folder", ("convergence", "store_dir"): "folder",
    ("atlas", "output"): "folder",
}

_GRID = ("phi_step", "k_ratio", "r", "mu", "xc_step")
_RAY = ("ray_address", "ray_cpus", "ray_task_trials", "ray_task_cpus")

# command -> [(options, when they go unused (args -> bool), why)]
UNUSED = {
    "study": [(("mu",), lambda a: a.which == "width", "the width study runs at the reference mu = 2"),
              (("xc_step", "k_ratio", "r", "phi_step", "mu", "closure", "fingers"), lambda a: a.which == "close",
               "the close study reads every grasp test the store holds, at its own parameters")],
    "convergence": [
        (("speeds", "timesteps", "store_dir"), lambda a: a.grid_step is None, "it applies with --grid-step only"),
        (("levels", "output"), lambda a: a.grid_step is not None, "it applies without --grid-step only"),
    ],
    "render": [(("phi1", "phi2", "r", "xc", "k_ratio", "jam_rule"), lambda a: a.gallery,
                "--gallery picks its own designs on the paper's grid")],
    "bench": [
        (_GRID, lambda a: a.what == "engine", "the grid flags apply to --what scan and analytic only"),
        (("fast_speed",), lambda a: a.what != "scan", "it applies to --what scan only"),
        (("workers", "certify"), lambda a: a.what != "analytic", "it applies to --what analytic only"),
        (("repeats",), lambda a: a.what != "engine", "it applies to --what engine only"),
    ],
    "sweep": [
        (("engine_scan", "fast_speed"), lambda a: a.backend == "analytic", "the analytic backend solves whole scans"),
        (_RAY, lambda a: a.executor != "ray", "it applies with --executor ray only"),
    ],
}
_ANALYTIC_ONLY = (("engine_impl",), lambda a: a.backend == "analytic", "the analytic backend runs no engine")
for _command in ("trial", "xcmax", "sweep"):
    UNUSED.setdefault(_command, []).append(_ANALYTIC_ONLY)
UNUSED["bench"].append((("engine_impl",), lambda a: a.what != "engine", "it applies to --what engine only"))
UNUSED.setdefault("validate", []).append(
    (("grasp",), lambda a: a.engine_impl != "c", "the grasp study runs on the C engine only (--engine-impl c)"))
for _command in ("sweep", "validate", "report"):
    UNUSED.setdefault(_command, []).append(
        (("fast_speed",), lambda a: a.engine_scan != "multi", "it applies with --engine-scan multi only"))


def given_options(parser: argparse.ArgumentParser, argv) -> set[str]:
    """The dests of the options the user typed (parsed again with every default suppressed)."""
    def suppress(p):
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    suppress(sub)
            elif action.dest not in ("help", "command") and action.option_strings:
                action.default = argparse.SUPPRESS

    suppress(parser)
    return set(vars(parser.parse_args(argv)))


def _flag(dest: str) -> str:
    return {"output": "-o", "r": "--r"}.get(dest, "--" + dest.replace("_", "-"))


def check_unused(args, given: set[str]) -> None:
    """ParameterError naming the first given option the command would not use, and why."""
    for names, unused, why in UNUSED.get(args.command, ()):
        hit = [n for n in names if n in given]
        if hit and unused(args):
            raise ParameterError(f"{_flag(hit[0])} is not used here: {why}; leave it out")


def _probe(folder: Path) -> None:
    """Create and remove a file in folder, or raise OSError: the only sure test of writing (root ignores modes)."""
    probe = folder / f".compliant-grasp-probe-{os.getpid()}"
    fd = os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
    os.close(fd)
    os.unlink(probe)


def check_output(path, kind: str, flag: str) -> None:
    """ParameterError unless path is a non-empty path where a kind ('file' or 'folder') can be written."""
    text = str(path)
    if not text.strip():
        raise ParameterError(f"{flag} {text!r} is not a path; valid: a {kind} path such as "
                             f"{'out.json' if kind == 'file' else 'report'}")
    target = Path(text)
    if kind == "file" and target.is_dir():
        raise ParameterError(f"{flag} {text}: is a folder; valid: a file path")
    if kind == "folder" and target.exists() and not target.is_dir():
        raise ParameterError(f"{flag} {text}: exists and is not a folder")
    existing = target if kind == "folder" and target.is_dir() else target.parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ParameterError(f"{flag} {text}: {existing} is not a folder")
    try:
        _probe(existing)
    except OSError as e:
        raise ParameterError(f"{flag} {text}: cannot be written ({existing}: {e.strerror or e})") from None


def check_outputs(args) -> None:
    for (command, dest), kind in OUTPUTS.items():
        if command != args.command:
            continue
        value = getattr(args, dest, None)
        if command == "study" and value is None:
            value = f"results/{args.which}.json"  # the study's default output
        if command == "convergence" and dest == "store_dir" and args.grid_step is None:
            continue
        if value is None or (command == "export" and value == "-"):
            continue
        if command == "render" and getattr(args, "gallery", False):
            kind = "folder"
        check_output(value, kind, _flag(dest))


def check(args, given: set[str]) -> None:
    """Every check of this module, before the command does any work."""
    check_unused(args, given)
    check_outputs(args)

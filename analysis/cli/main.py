"""The ``compliant-grasp`` command: parse, call one library function, print.

Bad arguments, library errors (:class:`ParameterError`), a path that is not a
usable result store (:class:`StoreError`) and an output or input file that
cannot be written or read (``OSError``: a read-only folder, a full disk) exit
with status 2 and one line on stderr; any other error of this package exits 1
with one line.
"""

from __future__ import annotations

import sys

from compliant_grasp.analysis.store import StoreError
from compliant_grasp.models import CompliantGraspError, ParameterError

from . import commands, grasp_study_commands, sample_commands, study_commands
from .parser import build_parser

COMMANDS = {
    "sensitivity": study_commands.cmd_sensitivity,
    "study": study_commands.cmd_study,
    "optimum": study_commands.cmd_optimum,
    "bench": study_commands.cmd_bench,
    "convergence": study_commands.cmd_convergence,
    "sweep": commands.cmd_sweep,
    "report": commands.cmd_report,
    "validate": commands.cmd_validate,
    "export": commands.cmd_export,
    "model": commands.cmd_model,
    "trial": commands.cmd_trial,
    "xcmax": commands.cmd_xcmax,
    "render": commands.cmd_render,
    "samples": sample_commands.cmd_samples,
    "grasp": grasp_study_commands.cmd_grasp,
}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if None not in (getattr(args, "phi1", None), getattr(args, "phi2", None)):
            commands._params(args)  # validate the design before any work, for every command
        rc = COMMANDS[args.command](args)
    except (ParameterError, StoreError) as e:
        sys.stderr.write(f"compliant-grasp {args.command}: error: {e}\n")
        return 2
    except OSError as e:  # a file this command reads or writes; outputs are renamed into place only when whole
        where = f"{e.filename}: " if e.filename else ""
        sys.stderr.write(f"compliant-grasp {args.command}: error: {where}{e.strerror or e}\n")
        return 2
    except CompliantGraspError as e:
        sys.stderr.write(f"compliant-grasp {args.command}: error: {e}\n")
        return 1
    return rc or 0

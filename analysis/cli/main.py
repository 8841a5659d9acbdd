"""The ``compliant-grasp`` command: parse, call one library function, print.

Bad arguments, library errors (:class:`ParameterError`), a path that is not a
usable result store (:class:`StoreError`) and an output or input file that
cannot be written or read (``OSError``: a read-only folder, a full disk) exit
with status 2 and one line on stderr; any other error of this package exits 1
with one line. A Ctrl-C exits 130 with one line saying what was kept and how
to resume, a closed output pipe 141 quietly (:mod:`.interrupts`). Every output
path and option combination is checked before any work (:mod:`.preflight`).
"""

from __future__ import annotations

import sqlite3
import sys

from compliant_grasp.analysis.store import StoreError
from compliant_grasp.models import CompliantGraspError, MissingDependencyError, ParameterError
from compliant_grasp.sim import mjwarp

from . import atlas_commands, commands, grasp_study_commands, interrupts, preflight, sample_commands, study_commands
from .parser import build_parser
from .tables import option_words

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
    "atlas": atlas_commands.cmd_atlas,
}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    given = preflight.given_options(build_parser(), argv)
    with interrupts.sigint_flagged():
        try:
            return _run(args, given)
        except BaseException as e:  # a Ctrl-C, however the interrupted code reported it
            if isinstance(e, KeyboardInterrupt) or interrupts.interrupted():
                return interrupts.interrupted_exit(args.command, args)
            raise


def _run(args, given: set[str]) -> int:
    try:
        if None not in (getattr(args, "phi1", None), getattr(args, "phi2", None)):
            commands._params(args)  # validate the design before any work, for every command
        preflight.check(args, given)
        if getattr(args, "engine_impl", "c") == "mjwarp" and args.command != "report":  # report reads rows only
            mjwarp.require()  # one line naming the install command, before any work
        rc = COMMANDS[args.command](args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
    except BrokenPipeError:
        return interrupts.broken_pipe_exit()
    except (ParameterError, StoreError, MissingDependencyError) as e:
        sys.stderr.write(f"compliant-grasp {args.command}: error: {option_words(str(e))}\n")
        return 2
    except sqlite3.DatabaseError as e:  # a store SQLite cannot use in a way the checks at opening did not see
        store = getattr(args, "store", None) or getattr(args, "store_dir", None) or "the store"
        sys.stderr.write(f"compliant-grasp {args.command}: error: {store}: {e}\n")
        return 2
    except OSError as e:  # a file this command reads or writes; outputs are renamed into place only when whole
        where = f"{e.filename}: " if e.filename else ""
        sys.stderr.write(f"compliant-grasp {args.command}: error: {where}{e.strerror or e}\n")
        return 2
    except CompliantGraspError as e:
        sys.stderr.write(f"compliant-grasp {args.command}: error: {e}\n")
        return 1
    return rc or 0

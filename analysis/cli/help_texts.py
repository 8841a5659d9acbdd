"""Help texts that several subcommands share: the exit statuses and the options' one-line meanings."""

EXIT_STATUS = ("exit status: 0 done; 1 a library error, or (sweep) trial errors; 2 a bad argument, an unusable store "
               "or output; 130 interrupted by Ctrl-C (what was kept is said in one line); 141 the output pipe closed")
SWEEP_EXIT_STATUS = ("exit status: 0 when every trial of the grid that the store holds solved; 1 when the store holds "
                     "trial errors of this grid, run now or by an earlier sweep (the summary line counts both), so a "
                     "rerun on the same store exits as the first run did; 2 a bad argument or an unusable store; "
                     "130 interrupted (every committed trial is kept: rerun to resume)")

LINK1_HELP = "after a first contact on link 1: push (the base keeps pushing) | actuate (problem.md section 2.3)"
FINGERS_HELP = "how the two fingers' pushes combine: independent | common_stop (problem.md section 4.2)"
BACKEND_HELP = "analytic: the quasi-static solver | engine: MuJoCo"

"""The analytic quasi-static solver, sweeps, store, comparison, figures, reports and the CLI."""

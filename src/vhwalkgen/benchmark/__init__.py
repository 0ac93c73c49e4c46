"""Benchmarks of the generator: what ``vhwalkgen bench`` measures, one concept per module.

===================  ==================================================================
module               measures
===================  ==================================================================
``environment``      machine, Python, NumPy and solver versions, git commit
``stats``            median / 99th percentile / worst, fitted power-law growth
``closed_loop``      per-tick times of a closed-loop walk; records its horizons
``replay``           the recorded horizons solved again (other backends, settings, gradients)
``finite_difference``  the SQP with finite-difference constraint Jacobians (bench only)
``peers``            the same horizons by CasADi + IPOPT and by SciPy SLSQP
``convergence``      converged (KKT 1e-6) versus the 2-iteration real-time setting
``scaling``          tick time over the preview length N and the number of previewed steps
``suite``            runs all of the above and writes the report (``report``)
===================  ==================================================================

Timings are wall-clock (``time.perf_counter``) and per-thread CPU time; on a shared machine the
wall-clock maxima belong to the host. The developers' tools that need a checkout (instruction
counts under valgrind, before/after against a git revision) live in the repository's
``benchmarks/`` folder, whose ``bench.py`` runs this suite and adds them to the same report.
"""

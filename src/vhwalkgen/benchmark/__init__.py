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
``instructions``     instruction counts per tick under valgrind (noise-free cost)
``suite``            runs all of the above and writes the report (``report``)
===================  ==================================================================

Timings are wall-clock (``time.perf_counter``) and per-thread CPU time; on a shared machine the
wall-clock maxima belong to the host, which is why the instruction counts are there.
"""

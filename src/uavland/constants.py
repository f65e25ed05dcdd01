"""Constants that more than one layer needs, in one place (importing this module is light).

``DEFAULT_DT`` is the engine's default time step; the command line takes its defaults from
here without importing the engine.
"""

#: The default time step [s]: the largest step at which the figures of the convergence study
#: (``benchmarks/bench_dt.py``, docs/convergence.rst) are converged, within 2 % of their
#: dt -> 0 estimates or their stated absolute tolerances. 2e-4 s missed that for the tipping of
#: the stability boundary (0.02 to 0.04 m/s) and for the rebound and the roll of the step drop
#: at a breakaway; the price is twice the steps (at fewer contact sub-steps each).
DEFAULT_DT = 1e-4
#: Standard gravity g [m/s^2] (the default of ``Physics.gravity``; acts along -z).
STANDARD_GRAVITY = 9.81

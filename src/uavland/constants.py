"""Constants that more than one layer needs, in one place (importing this module is light).

``DEFAULT_DT`` is the engine's default time step; the command line takes its defaults from
here without importing the engine.
"""

#: The default time step [s]. At it, the figures of the convergence study
#: (``benchmarks/bench_dt.py``, docs/convergence.rst) are within 2 % of their dt -> 0
#: estimates or their stated absolute tolerances, except three small ones (the step drop's
#: largest roll by 0.016 deg, the flat landing's steady roll by 0.021 deg, the 15 deg boundary
#: by 0.022 m/s). 2e-4 s missed by more: the boundaries by up to 0.023 m/s, the step drop's
#: largest roll by 0.06 deg. The price is twice the steps of 2e-4 s.
DEFAULT_DT = 1e-4
#: Revision of the engine's numerics: part of every landing's content key
#: (:mod:`uavland.sweep.tasks`), so that a results store never hands back a result computed by
#: an earlier engine. 1: the explicit contact step of 0.1.0's first releases; 2: the contacts
#: integrated on sub-steps with elasto-plastic friction (issue 15).
ENGINE_REVISION = 2
#: Standard gravity g [m/s^2] (the default of ``Physics.gravity``; acts along -z).
STANDARD_GRAVITY = 9.81

"""Constants that more than one layer needs, in one place (importing this module is light).

``DEFAULT_DT`` is the engine's default time step; the command line takes its defaults from
here without importing the engine.
"""

#: The default time step [s]. At it, the figures of the convergence study
#: (``benchmarks/bench_dt.py``, docs/convergence.rst) are within 2 % of their dt -> 0
#: estimates or their stated absolute tolerances, except one small one (the step drop's
#: largest roll, by 0.016 deg). 2e-4 s misses by more: the boundaries by up to 0.029 m/s, the
#: step drop's largest roll by 0.022 deg, the energy balance error of the step and slope drops
#: beyond 0.5 % of the impact energy. The price is twice the steps of 2e-4 s.
DEFAULT_DT = 1e-4
#: Revision of the engine's numerics: part of every landing's content key
#: (:mod:`uavland.sweep.tasks`), so that a results store never hands back a result computed by
#: an earlier engine. 1: the explicit contact step of 0.1.0's first releases; 2: the contacts
#: integrated on sub-steps with elasto-plastic friction (issue 15); 3: the footpads' Delassus
#: matrix computed by the moving steps themselves, slides located inside their sub-steps and
#: transient sub-steps of 0.125 / rate (issue 15).
ENGINE_REVISION = 3
#: Standard gravity g [m/s^2] (the default of ``Physics.gravity``; acts along -z).
STANDARD_GRAVITY = 9.81

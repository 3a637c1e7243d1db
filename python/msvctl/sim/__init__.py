"""The closed loop and what is measured of it.

- :mod:`msvctl.sim.loop`: :func:`simulate` (the software-in-the-loop run), :class:`SimResult`;
- :mod:`msvctl.sim.metrics`: the metrics of a run;
- :mod:`msvctl.sim.checks`: whether a run lost the vehicle, by the scenario's ``[checks]``;
- :mod:`msvctl.sim.theory`: the sampled closed loop's analysis (the observer's bounds).
"""

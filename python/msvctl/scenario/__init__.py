"""Scenarios: the TOML description of one run and the parts it is made of.

- :mod:`msvctl.scenario.scenario`: the scenario file (:func:`load_scenario`, :class:`Scenario`);
- :mod:`msvctl.scenario.references`, :mod:`msvctl.scenario.disturbances`: the reference
  trajectory and the disturbance;
- :mod:`msvctl.scenario.sea`, :mod:`msvctl.scenario.sensors`: current, thruster dynamics,
  fault events, and the sensors;
- :mod:`msvctl.scenario.nav_sensors`: the navigator's sensors (``[nav_sensors]``, suites in
  ``msvctl/sensor_suites/``);
- :mod:`msvctl.scenario.nmpc_settings`: the ``[nmpc]`` table.
"""

"""The controllers and what they share.

- :mod:`msvctl.control.interface`: :class:`~msvctl.control.interface.ControllerLike`, the
  interface the closed loop drives (``step``, ``set_faults``, ``lost``, ``report_applied``);
- :mod:`msvctl.control.controller`: the C controllers (DOB-MPC, I-MPC, DOB-SMC);
- :mod:`msvctl.control.allocation`: thrust allocation, faults and lost directions;
- :mod:`msvctl.control.nmpc`: the online NMPC peers (CasADi);
- :mod:`msvctl.control.configure`, :mod:`msvctl.control.factory`: a controller built from
  a scenario's tables, by kind.
"""

"""The software-in-the-loop plant: RK4 integration of the perturbed vehicle in C."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from msvctl._core import FloatArray, Precision, backend, check, get, put, vector
from msvctl.model.vehicle import Vehicle, vehicle_struct

__all__ = ["Plant"]


class Plant:
    """Perturbed ("true") vehicle dynamics with the nominal model for the lumped disturbance.

    ``step`` integrates with fixed-step RK4 (``n_sub`` steps of ``h``) holding the thrust
    constant and reading the disturbance at the RK4 stage times; it also returns the true
    lumped disturbance W (letter eq. 2) such that M_n nu_dot = -n_n + B_n T + W.

    ``truth.thruster_gain`` (ones unless set) scales column i of the true thrust matrix
    B_t: thruster i delivers ``thruster_gain[i]`` times the thrust it is given, and W
    includes the difference (B_t G - B_n) T, as every other model error.
    """

    def __init__(self, truth: Vehicle, nominal: Vehicle, precision: Precision = "double") -> None:
        if truth.n_thrusters != nominal.n_thrusters:
            raise ValueError("truth and nominal vehicles must have the same thruster count")
        be = self._be = backend(precision)
        self._p = be.ffi.new("msv_plant *")
        check(
            be,
            be.lib.msv_plant_init(self._p, vehicle_struct(be, truth), vehicle_struct(be, nominal)),
            "plant init",
        )
        gain = truth.thruster_gain
        if gain is not None and np.any(gain != 1.0):  # B_t column i times the gain
            for i, g in enumerate(gain):
                for r in range(6):
                    self._p.B_t[r][i] = self._p.B_t[r][i] * float(g)
        self.n_thrusters = truth.n_thrusters
        self._eta = be.ffi.new("msv_real[6]")
        self._nu = be.ffi.new("msv_real[6]")
        self._w = be.ffi.new("msv_real[6]")
        self._acc = be.ffi.new("msv_real[6]")
        self._t = be.ffi.new(f"msv_real[{self.n_thrusters}]")
        self._cmd = be.ffi.new(f"msv_real[{self.n_thrusters}]")
        self._tmean = be.ffi.new(f"msv_real[{self.n_thrusters}]")

    def step(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        thrust: npt.ArrayLike,
        d_stages: npt.ArrayLike,
        h: float,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Advance by ``n_sub = (len(d_stages) - 1) // 2`` RK4 steps of ``h`` seconds.

        Args:
            d_stages: (2 n_sub + 1, 6) disturbance wrench at t0, t0 + h/2, t0 + h, ...

        Returns:
            (eta, nu, w_true, nu_dot) at the end of the interval.
        """
        be = self._be
        d = np.ascontiguousarray(d_stages, dtype=be.dtype)
        if d.ndim != 2 or d.shape[1] != 6 or d.shape[0] < 3 or d.shape[0] % 2 == 0:
            raise ValueError(f"d_stages must have shape (2 n_sub + 1, 6), got {d.shape}")
        n_sub = (d.shape[0] - 1) // 2
        put(be, self._eta, vector(eta, 6, "eta"))
        put(be, self._nu, vector(nu, 6, "nu"))
        put(be, self._t, vector(thrust, self.n_thrusters, "thrust"))
        dp = be.ffi.cast("msv_real *", be.ffi.from_buffer(d))
        st = be.lib.msv_plant_step(
            self._p, self._eta, self._nu, self._t, dp, n_sub, float(h), self._w, self._acc
        )
        check(be, st, "plant step")
        return (
            get(be, self._eta, (6,)),
            get(be, self._nu, (6,)),
            get(be, self._w, (6,)),
            get(be, self._acc, (6,)),
        )

    def accel(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        thrust: npt.ArrayLike,
        d: npt.ArrayLike,
        current: npt.ArrayLike | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """True acceleration nu_dot and lumped disturbance W at one instant, with the current
        row ``[v_c, v_c_dot]`` (NED; ``None``: no current, the model :meth:`step`
        integrates; a row of zeros is :meth:`step_sea`'s current model, the same to
        rounding)."""
        be = self._be
        put(be, self._eta, vector(eta, 6, "eta"))
        put(be, self._nu, vector(nu, 6, "nu"))
        put(be, self._t, vector(thrust, self.n_thrusters, "thrust"))
        dd = be.ffi.new("msv_real[6]")
        put(be, dd, vector(d, 6, "d"))
        cc = be.ffi.NULL
        if current is not None:
            cc = be.ffi.new("msv_real[6]")
            put(be, cc, vector(current, 6, "current"))
        st = be.lib.msv_plant_accel(
            self._p, self._eta, self._nu, self._t, dd, cc, self._acc, self._w
        )
        check(be, st, "plant accel")
        return get(be, self._acc, (6,)), get(be, self._w, (6,))

    # ---- the sea: current, thruster dynamics, failed thrusters -----------------

    def set_thrusters(
        self,
        time_constant: npt.ArrayLike | None = None,
        rate_limit: npt.ArrayLike | None = None,
        dead_band: npt.ArrayLike | None = None,
    ) -> None:
        """Thruster dynamics of :meth:`step_sea` (``msv_plant_set_thrusters``).

        Each argument is ``None`` (off) or a scalar / one value per thruster, >= 0 with
        0 = off: first-order lag time constant (s), rate limit (N/s), dead band (N).
        """
        be, n = self._be, self.n_thrusters
        args = []
        for name, v in (
            ("time_constant", time_constant),
            ("rate_limit", rate_limit),
            ("dead_band", dead_band),
        ):
            if v is None:
                args.append(be.ffi.NULL)
                continue
            a = np.broadcast_to(np.asarray(v, dtype=np.float64), (n,))
            buf = be.ffi.new(f"msv_real[{n}]")
            put(be, buf, vector(a, n, name))
            args.append(buf)
        check(be, be.lib.msv_plant_set_thrusters(self._p, *args), "plant set_thrusters")

    def step_sea(
        self,
        eta: npt.ArrayLike,
        nu: npt.ArrayLike,
        thrust: npt.ArrayLike,
        cmd: npt.ArrayLike,
        d_stages: npt.ArrayLike,
        h: float,
        current_stages: npt.ArrayLike | None = None,
        failed: int = 0,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Advance with the current, the thruster dynamics and failed thrusters.

        Args:
            thrust: the applied thrust at the start (the plant's thruster state).
            cmd: the commanded thrust, held over the interval.
            d_stages: as :meth:`step`.
            current_stages: ``None`` or (2 n_sub + 1, 6) rows ``[v_c, v_c_dot]`` (NED, m/s
                and m/s^2) at the RK4 stage times.
            failed: bit mask of failed thrusters (they give zero thrust).

        Returns:
            (eta, nu, thrust at the end, mean thrust over the interval, w_true, nu_dot);
            w_true and nu_dot at the end, with the applied thrust there (see plant.h).
        """
        be, n = self._be, self.n_thrusters
        d = np.ascontiguousarray(d_stages, dtype=be.dtype)
        if d.ndim != 2 or d.shape[1] != 6 or d.shape[0] < 3 or d.shape[0] % 2 == 0:
            raise ValueError(f"d_stages must have shape (2 n_sub + 1, 6), got {d.shape}")
        n_sub = (d.shape[0] - 1) // 2
        cp = be.ffi.NULL
        if current_stages is not None:
            c = np.ascontiguousarray(current_stages, dtype=be.dtype)
            if c.shape != d.shape:
                raise ValueError(f"current_stages must have shape {d.shape}, got {c.shape}")
            cp = be.ffi.cast("msv_real *", be.ffi.from_buffer(c))
        put(be, self._eta, vector(eta, 6, "eta"))
        put(be, self._nu, vector(nu, 6, "nu"))
        put(be, self._t, vector(thrust, n, "thrust"))
        put(be, self._cmd, vector(cmd, n, "cmd"))
        dp = be.ffi.cast("msv_real *", be.ffi.from_buffer(d))
        st = be.lib.msv_plant_step_sea(
            self._p, self._eta, self._nu, self._t, self._cmd, int(failed), dp, cp, n_sub,
            float(h), self._tmean, self._w, self._acc,
        )  # fmt: skip
        check(be, st, "plant step_sea")
        return (
            get(be, self._eta, (6,)),
            get(be, self._nu, (6,)),
            get(be, self._t, (n,)),
            get(be, self._tmean, (n,)),
            get(be, self._w, (6,)),
            get(be, self._acc, (6,)),
        )

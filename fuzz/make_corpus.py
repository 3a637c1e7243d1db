"""Write the seed corpus of fuzz/fuzz_ctrl.c (format: fuzz/README.md).

Every number comes from the bundled vehicle and scenario TOML files (through the msvctl
package), encoded as raw IEEE-754 doubles so that the seeds decode exactly:

- ``paper_dob_mpc``: the letter's DOB-MPC on its spiral (paper.toml), limits off;
- ``station_i_mpc_limits``: I-MPC holding a station with thrust limits (station_keeping.toml);
- ``paper_dob_smc_layer``: DOB-SMC with a boundary layer K_s dt (the distance the sliding
  variable moves in one sample under the switching gain, the classic chattering bound);
- ``dive_faults``: realistic_dive.toml with one failed thruster, then both verticals failed
  (heave and roll lost), report_applied and a reset in between.

It also writes fuzz/regressions/: inputs that reproduce defects found while writing the
harness (see fuzz/README.md); each must run clean once the defect is fixed.

Usage: ``PYTHONPATH=python python fuzz/make_corpus.py [CORPUS_DIR [REGRESSION_DIR]]``
(defaults fuzz/corpus and fuzz/regressions).
"""

from __future__ import annotations

import dataclasses
import struct
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from msvctl.model.vehicle import Vehicle
from msvctl.scenario.scenario import Scenario, load_scenario

# Controller kinds (msv_ctrl_kind) and operation codes of the harness (fuzz/README.md).
KIND = {"dob-mpc": 0, "i-mpc": 1, "dob-smc": 2}
OP_STEP, OP_EDIT, OP_REPEAT, OP_FAULTS, OP_APPLIED, OP_RESET, OP_PLANT, OP_MODEL = range(8)
MAX_SUB = 4  # FZ_MAX_SUB in fuzz_ctrl.c
# bits of the extension block (decode_extension in fuzz_ctrl.c)
EXT_WRENCH, EXT_PRIO, EXT_RATE, EXT_METHOD = 1, 2, 4, 8
EXT_PITCH, EXT_ORDER, EXT_POSE, EXT_VEL = 16, 32, 64, 128
RATE_SAMPLES = 10  # seed rate limits: thrust_max reached in this many samples


class Writer:
    """Byte encoder matching the harness's reader."""

    def __init__(self) -> None:
        self.buf = bytearray()

    def u8(self, v: int) -> None:
        """One byte."""
        self.buf.append(v & 0xFF)

    def real(self, v: float) -> None:
        """A raw double: tag 0x00, then 8 bytes little endian."""
        self.u8(0x00)
        self.buf += struct.pack("<d", float(v))

    def reals(self, xs: object) -> None:
        """Several raw doubles."""
        for x in np.asarray(xs, dtype=float).ravel():
            self.real(float(x))


def encode_config(
    w: Writer,
    kind: str,
    veh: Vehicle,
    sc: Scenario,
    limits: bool,
    boundary_layer: float,
    ext: Callable[[Writer], None] | None = None,
) -> None:
    """Kind, flags, vehicle and controller settings in the harness's order; ``ext`` writes
    the extension block (flags byte and fields), else a 0 flags byte (defaults)."""
    c = sc.controller
    w.u8(KIND[kind])
    w.u8(1 if limits else 0)
    w.real(veh.mass)
    w.reals(np.diag(veh.inertia_cg))
    w.reals([veh.inertia_cg[0, 1], veh.inertia_cg[0, 2], veh.inertia_cg[1, 2]])
    w.reals(veh.r_g)
    w.reals(veh.r_b)
    w.real(veh.weight)
    w.real(veh.buoyancy)
    w.reals(np.diag(veh.added_mass))
    pairs = [(i, j) for i in range(6) for j in range(i + 1, 6)]
    off = [(k, veh.added_mass[i, j]) for k, (i, j) in enumerate(pairs) if veh.added_mass[i, j]]
    w.u8(len(off))
    for k, val in off:
        w.u8(k)
        w.real(val)
    w.reals(veh.d_lin)
    w.reals(veh.d_quad)
    w.u8(veh.n_thrusters - 1)
    for i in range(veh.n_thrusters):
        w.reals(veh.thruster_pos[i])
        w.reals(veh.thruster_dir[i])
        w.real(veh.thrust_min[i])
        w.real(veh.thrust_max[i])
    w.real(sc.dt)
    w.real(c.Tp)
    w.u8(c.rc)
    w.reals(c.observer_bandwidth)
    w.reals(np.ones(veh.n_thrusters))  # allocation weights: the library default
    w.real(c.k_i)
    w.real(c.integral_limit)
    w.real(c.c_s)
    w.real(c.k_s)
    w.real(boundary_layer)
    if ext is None:
        w.u8(0)  # no extension block: the library's defaults
    else:
        ext(w)


def encode_steps(w: Writer, sc: Scenario, n_steps: int, repeat: int) -> None:
    """Steps along the scenario's reference from its initial state, with repeats."""
    ref = sc.reference()
    eta, nu = sc.initial_state(ref)
    for k in range(n_steps):
        t = k * sc.dt
        eta_r, eta_dot_r, eta_ddot_r = ref.evaluate(t)
        w.u8(OP_STEP)
        w.reals(eta if k == 0 else eta_r)
        w.reals(nu)
        w.reals(eta_r)
        w.reals(eta_dot_r)
        w.reals(eta_ddot_r)
        w.u8(OP_REPEAT)
        w.u8(repeat - 1)


def encode_plant(w: Writer, sc: Scenario, veh: Vehicle) -> None:
    """A plant step with the scenario's mass uncertainty and disturbance at t = 0."""
    scales = sc.uncertainty.scales()
    n_sub = min(sc.plant_substeps, MAX_SUB)
    w.u8(OP_PLANT)
    w.real(scales.get("mass", 1.0))
    w.u8(n_sub - 1)
    w.real(sc.dt / sc.plant_substeps)
    w.reals(np.asarray(sc.disturbance().evaluate(0.0), dtype=float).reshape(-1)[:6])


def seeds() -> dict[str, bytes]:
    """All seed inputs by name."""
    out: dict[str, bytes] = {}
    paper = load_scenario("paper")
    station = load_scenario("station_keeping")
    dive = load_scenario("realistic_dive")

    veh = paper.nominal_vehicle()
    w = Writer()
    encode_config(w, "dob-mpc", veh, paper, paper.thrust_limits, paper.controller.boundary_layer)
    encode_steps(w, paper, 4, 4)
    w.u8(OP_MODEL)
    encode_plant(w, paper, veh)
    out["paper_dob_mpc"] = bytes(w.buf)

    veh = station.nominal_vehicle()
    w = Writer()
    encode_config(w, "i-mpc", veh, station, True, station.controller.boundary_layer)
    encode_steps(w, station, 3, 8)
    encode_plant(w, station, veh)
    out["station_i_mpc_limits"] = bytes(w.buf)

    veh = paper.nominal_vehicle()
    w = Writer()
    encode_config(w, "dob-smc", veh, paper, False, paper.controller.k_s * paper.dt)
    encode_steps(w, paper, 3, 6)
    out["paper_dob_smc_layer"] = bytes(w.buf)

    veh = dive.nominal_vehicle()
    names = list(veh.thruster_names)
    verticals = [i for i in range(veh.n_thrusters) if abs(veh.thruster_dir[i][2]) > 0.99]
    w = Writer()
    encode_config(w, "dob-mpc", veh, dive, dive.thrust_limits, dive.controller.boundary_layer)
    encode_steps(w, dive, 2, 3)
    w.u8(OP_FAULTS)  # one thruster failed: rank kept
    w.u8(1 << names.index(names[0]))
    w.u8(0)
    encode_steps(w, dive, 2, 3)
    w.u8(OP_APPLIED)
    w.u8(0)  # the last output, as applied
    w.u8(OP_FAULTS)  # both verticals failed: DOF lost
    mask = sum(1 << i for i in verticals)
    w.u8(mask)
    w.u8(0)
    encode_steps(w, dive, 2, 3)
    w.u8(OP_RESET)
    encode_steps(w, dive, 1, 2)
    out["dive_faults"] = bytes(w.buf)

    # the allocator's settings: two_thruster_failure.toml's axis priorities, wrench weights,
    # rate limits (full thrust in RATE_SAMPLES samples) with thrust limits, far from the
    # reference (saturated wrenches), then its fault set and an applied-thrust report
    tf = load_scenario("two_thruster_failure")
    veh = tf.nominal_vehicle()
    al = tf.allocation
    prio = al.priorities if al.priorities is not None else (0,) * 6
    rate = np.asarray(veh.thrust_max, dtype=float) / (RATE_SAMPLES * tf.dt)

    def alloc_ext(wr: Writer) -> None:
        wr.u8(EXT_WRENCH | EXT_PRIO | EXT_RATE | EXT_METHOD)
        wr.reals(al.wrench_weights if al.wrench_weights is not None else np.ones(6))
        for level in prio:
            wr.u8(int(level))
        wr.reals(rate)
        wr.u8(0)  # MSV_ALLOC_OPTIMAL
        wr.u8(0)  # the default iteration budget

    w = Writer()
    encode_config(w, "dob-mpc", veh, tf, True, tf.controller.boundary_layer, alloc_ext)
    ref = tf.reference()
    eta, nu = tf.initial_state(ref)
    far = ref.evaluate(tf.duration / 2.0)  # the reference half a run ahead: saturated
    for _ in range(3):
        encode_input(w, eta=eta, nu=nu, eta_r=far[0], eta_dot_r=far[1], eta_ddot_r=far[2])
        w.u8(OP_REPEAT)
        w.u8(3)
    failed = [int(i) for i in tf.events[0].thrusters]  # thruster indices
    w.u8(OP_FAULTS)
    w.u8(sum(1 << i for i in failed) & 0xFF)
    w.u8(0)
    w.u8(OP_APPLIED)
    w.u8(0)
    encode_input(w, eta=eta, nu=nu, eta_r=far[0], eta_dot_r=far[1], eta_ddot_r=far[2])
    w.u8(OP_REPEAT)
    w.u8(3)
    out["failure_alloc_priorities_rate"] = bytes(w.buf)

    # the real-sensor layer: noisy_sensors.toml's observer order 2 and pre-filters, steps
    # along the reference, a NaN sample (failed step), a skip, a report, re-primed steps
    ns = load_scenario("noisy_sensors")
    veh = ns.nominal_vehicle()
    nc = ns.controller

    def sensor_ext(wr: Writer) -> None:
        wr.u8(EXT_PITCH | EXT_ORDER | EXT_POSE | EXT_VEL)
        wr.real(nc.pitch_limit)
        wr.u8(nc.observer_order)
        wr.reals(nc.pose_filter_gain)
        wr.reals(nc.velocity_filter_bandwidth)

    w = Writer()
    encode_config(w, "dob-mpc", veh, ns, ns.thrust_limits, nc.boundary_layer, sensor_ext)
    encode_steps(w, ns, 3, 3)
    w.u8(OP_EDIT)  # a NaN velocity sample: the step fails, the observer re-primes
    w.u8(6)
    w.real(float("nan"))
    w.u8(OP_STEP)  # a good sample again (operation 7)
    ref = ns.reference()
    eta_r, eta_dot_r, eta_ddot_r = ref.evaluate(3 * ns.dt)
    w.reals(eta_r)
    w.reals(np.zeros(6))
    w.reals(eta_r)
    w.reals(eta_dot_r)
    w.reals(eta_ddot_r)
    w.u8(OP_MODEL)  # operation 8
    w.u8(OP_RESET)  # operation 9, odd: a skip
    w.u8(OP_APPLIED)
    w.u8(0)
    w.u8(OP_REPEAT)
    w.u8(4)
    out["sensors_reprime_skip"] = bytes(w.buf)
    return out


def cross_vehicle(veh: Vehicle, arm: float) -> Vehicle:
    """``veh`` with six thrusters in pairs along x, y, z at +-arm (full rank for any arm)."""
    pos = np.array(
        [[0, arm, 0], [0, -arm, 0], [0, 0, arm], [0, 0, -arm], [arm, 0, 0], [-arm, 0, 0]],
        dtype=float,
    )
    axes = np.repeat(np.eye(3), 2, axis=0)
    return dataclasses.replace(
        veh,
        thruster_names=tuple(f"c{i}" for i in range(6)),
        thruster_pos=pos,
        thruster_dir=axes,
        thrust_min=np.full(6, -1.0),
        thrust_max=np.full(6, 1.0),
    )


def encode_input(w: Writer, **fields: object) -> None:
    """One OP_STEP record; missing fields are zero."""
    w.u8(OP_STEP)
    for key in ("eta", "nu", "eta_r", "eta_dot_r", "eta_ddot_r"):
        w.reals(fields.get(key, np.zeros(6)))


def regressions() -> dict[str, bytes]:
    """Inputs that reproduce the defects reported in fuzz/README.md."""
    out: dict[str, bytes] = {}
    paper = load_scenario("paper")
    veh = paper.nominal_vehicle()
    big = sys.float_info.max

    # 1. I-MPC returns MSV_OK with NaN in tau_achieved: with moment arms of 1e4 m (rank
    #    still 6: eigenvalue ratio 1e-8 > MSV_RANK_RTOL) a surge command of DBL_MAX / 2
    #    gives T0 = T1 = DBL_MAX / 4; B T then forms arm * T0 = inf on the yaw row, and
    #    -inf + inf = NaN. The DOB kinds catch it in msv_ndob_commit, I-MPC does not.
    arm = 1.0e4
    cross = cross_vehicle(veh, arm)
    m00 = cross.mass + cross.added_mass[0, 0]
    w = Writer()
    encode_config(w, "i-mpc", cross, paper, False, paper.controller.boundary_layer)
    a = np.zeros(6)
    a[0] = 0.5 * big / m00
    encode_input(w, eta_ddot_r=a)
    out["i_mpc_nan_tau_achieved"] = bytes(w.buf)

    # 2. report_applied accepts finite thrusts whose wrench B T overflows (8 x 0.9 DBL_MAX
    #    along x) and stores inf as the observer's applied wrench: MSV_OK, then every DOB
    #    step fails with MSV_E_NONFINITE until a reset.
    w = Writer()
    encode_config(w, "dob-mpc", veh, paper, False, paper.controller.boundary_layer)
    w.u8(OP_APPLIED)
    w.u8(1)  # explicit thrust values follow
    w.reals(np.full(veh.n_thrusters, 0.9 * big))
    out["report_applied_inf_wrench"] = bytes(w.buf)

    # 3. msv_plant_accel returns MSV_OK with NaN: a finite surge speed whose quadratic
    #    damping d_quad u |u| overflows (u = sqrt(DBL_MAX), times d_quad > 1).
    w = Writer()
    encode_config(w, "dob-mpc", veh, paper, False, paper.controller.boundary_layer)
    nu = np.zeros(6)
    nu[0] = big**0.5
    encode_input(w, nu=nu)
    w.u8(OP_PLANT)
    w.real(1.0)  # truth = nominal
    w.u8(0)  # one sub-step
    w.real(paper.dt)
    w.reals(np.zeros(6))
    out["plant_accel_nan"] = bytes(w.buf)
    return out


def write(out_dir: Path, inputs: dict[str, bytes]) -> None:
    """Write each input as one file."""
    out_dir.mkdir(parents=True, exist_ok=True)
    for name, data in inputs.items():
        (out_dir / name).write_bytes(data)
        print(f"{out_dir / name}: {len(data)} bytes")


def main(argv: list[str]) -> int:
    """Write the seeds and the regression inputs (directories from argv, see above)."""
    here = Path(__file__).resolve().parent
    write(Path(argv[1]) if len(argv) > 1 else here / "corpus", seeds())
    write(Path(argv[2]) if len(argv) > 2 else here / "regressions", regressions())
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

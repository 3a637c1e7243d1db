"""The navigator (c_src/nav.c) against a numpy implementation written from docs/navigation.md.

The oracle below follows the document's equations and its step order, not the C code: full
matrices per axis and the textbook Kalman update, each axis replayed on its own from its own
start. It runs the double build of the C navigator on random sample patterns (delays,
outliers, forced accepts, frozen drivers, bad values, initialisation from late fixes) and
compares every output of every sample, to 1e-9 relative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

H = 32
MAX_POS, MAX_VEL, MAX_ACC, MAX_ANGLE, MAX_RATE, MAX_AGE = 1e7, 100.0, 100.0, 1000.0, 100.0, 1e6
STD_NONE = 1.0e6
B = {
    "FIX_STALE": 0x01,
    "DVL_STALE": 0x02,
    "DEPTH_STALE": 0x04,
    "AHRS_STALE": 0x08,
    "FIX_REJECTED": 0x10,
    "FIX_FROZEN": 0x20,
    "DVL_FROZEN": 0x40,
    "TOO_OLD": 0x80,
    "NO_INIT": 0x100,
    "FIX_RESET": 0x200,
    "DVL_REJECTED": 0x400,
    "DVL_RESET": 0x800,
    "INPUT": 0x1000,
    "DEPTH_FROZEN": 0x2000,
    "AHRS_FROZEN": 0x4000,
}


def rot(att: np.ndarray) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi), body to NED."""
    ph, th, ps = att
    cx, sx, cy, sy, cz, sz = (
        math.cos(ph),
        math.sin(ph),
        math.cos(th),
        math.sin(th),
        math.cos(ps),
        math.sin(ps),
    )
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass
class Slot:
    prior: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    acc: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    ahrs_ok: bool = False
    fix: dict[int, list[Any]] = field(default_factory=dict)  # axis -> [z, r, reset]
    depth: list[float] | None = None
    dvl: list[Any] | None = None  # [z(3), r, reset]
    init: set[int] = field(default_factory=set)


class Oracle:
    def __init__(self, cfg: dict[str, Any]) -> None:
        self.c = cfg
        dt, q = cfg["dt"], cfg["accel_psd"]
        self.bias = cfg["depth_bias_std"] > 0
        qb = cfg["bias_walk_psd"] if self.bias else 0.0
        F2 = np.array([[1.0, dt], [0.0, 1.0]])
        Q2 = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        self.F = [F2, F2, np.block([[F2, np.zeros((2, 1))], [np.zeros((1, 2)), np.eye(1)]])]
        Qz = np.zeros((3, 3))
        Qz[:2, :2] = Q2
        Qz[2, 2] = qb * dt
        self.Q = [Q2, Q2, Qz]
        self.G = [
            np.array([dt**2 / 2, dt]),
            np.array([dt**2 / 2, dt]),
            np.array([dt**2 / 2, dt, 0.0]),
        ]
        self.k = 0
        self.post: list[tuple[np.ndarray, np.ndarray] | None] = [None, None, None]
        self.init_k: list[int | None] = [None, None, None]
        self.hist: dict[int, Slot] = {}
        self.att = np.zeros(3)
        self.rates = np.zeros(3)
        self.ahrs_age = 0.0
        self.have_ahrs = False
        self.R = np.eye(3)
        self.since = {"fix": 0.0, "dvl": 0.0, "depth": 0.0}
        self.have = set()
        self.last: dict[str, Any] = {}
        self.run = {"fix": 0, "dvl": 0}
        self.n: dict[str, int] = {}

    def count(self, name: str) -> None:
        self.n[name] = self.n.get(name, 0) + 1

    # ---- helpers ----
    def back(self, age: float) -> int | None:
        x = age * (1.0 / self.c["dt"]) + 0.5
        if not x < H:
            return None
        n = int(x)
        return None if n > self.k else n

    def running_at(self, a: int, j: int) -> bool:
        return self.init_k[a] is not None and self.init_k[a] <= j

    def fused(self, name: str, age: float) -> None:
        if name not in self.have or age < self.since[name]:
            self.since[name] = age
        self.have.add(name)

    @staticmethod
    def merge(rec: list[Any], z: Any, r: float) -> None:
        z1, r1 = rec[0], rec[1]
        rec[0] = (z1 * r + z * r1) / (r1 + r)
        rec[1] = r1 * r / (r1 + r)

    def init_axis(self, a: int, j: int, p: float, Ppp: float, Ppb: float, Pbb: float) -> None:
        v = 0.0
        for i in range(j, max(0, self.k - (H - 1)) - 1, -1):
            if (j - i) * self.c["dt"] > self.c["dvl_timeout"]:
                break
            d = self.hist[i].dvl
            if d is not None:
                v = float(d[0][a])
                break
        iv = self.c["init_vel_std"] ** 2
        if a < 2:
            s, P = np.array([p, v]), np.array([[Ppp, 0.0], [0.0, iv]])
        else:
            s = np.array([p, v, 0.0])
            P = np.array([[Ppp, 0.0, Ppb], [0.0, iv, 0.0], [Ppb, 0.0, Pbb]])
        slot = self.hist[j]
        while len(slot.prior) < 3:
            slot.prior.append((np.zeros(0), np.zeros((0, 0))))
        slot.prior[a] = (s, P)
        slot.init.add(a)
        self.init_k[a] = j

    @staticmethod
    def kf(
        s: np.ndarray, P: np.ndarray, h: np.ndarray, z: float, r: float
    ) -> tuple[np.ndarray, np.ndarray]:
        Ph = P @ h
        S = h @ Ph + r
        return s + Ph / S * (z - h @ s), P - np.outer(Ph, Ph) / S

    def apply(
        self, slot: Slot, a: int, s: np.ndarray, P: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        n = 2 if a < 2 else 3
        hp, hv = np.eye(n)[0], np.eye(n)[1]
        if a in slot.fix:
            z, r, reset = slot.fix[a]
            if reset:
                s, P = s.copy(), P.copy()
                s[0] = z
                P[0, :] = 0.0
                P[:, 0] = 0.0
                P[0, 0] = r
            else:
                s, P = self.kf(s, P, hp, z, r)
        if a == 2 and slot.depth is not None:
            s, P = self.kf(s, P, np.array([1.0, 0.0, 1.0]), slot.depth[0], slot.depth[1])
        if slot.dvl is not None:
            z, r, reset = slot.dvl
            if reset:
                s, P = s.copy(), P.copy()
                s[1] = z[a]
                P[1, :] = 0.0
                P[:, 1] = 0.0
                P[1, 1] = r
            else:
                s, P = self.kf(s, P, hv, z[a], r)
        return s, P

    def predict(
        self, a: int, s: np.ndarray, P: np.ndarray, acc: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        return self.F[a] @ s + self.G[a] * acc[a], self.F[a] @ P @ self.F[a].T + self.Q[a]

    # ---- one step (docs/navigation.md, "One step, in order") ----
    def step(self, m: dict[str, Any]) -> dict[str, Any]:
        c, k = self.c, self.k
        slot = Slot()
        self.hist[k] = slot
        self.hist.pop(k - H, None)
        for name in self.since:
            self.since[name] += c["dt"]
        self.ahrs_age += c["dt"]
        health = 0
        fresh: set[int] = set()
        jmin = k
        # AHRS
        if m["ahrs_valid"]:
            att, rates = np.array(m["att"]), np.array(m["rates"])
            if not (
                np.all(np.abs(att) <= MAX_ANGLE)
                and np.all(np.abs(rates) <= MAX_RATE)
                and 0 <= m["ahrs_age"] <= MAX_AGE
            ):
                self.count("ahrs_rejected")
                health |= B["INPUT"]
            elif "ahrs" in self.last and np.array_equal(
                self.last["ahrs"], np.concatenate([att, rates])
            ):
                self.count("ahrs_stale")
                health |= B["AHRS_FROZEN"]
            else:
                self.last["ahrs"] = np.concatenate([att, rates])
                self.att, self.rates, self.ahrs_age, self.have_ahrs = (
                    att,
                    rates,
                    m["ahrs_age"],
                    True,
                )
                self.R = rot(att)
        ahrs_stale = not self.have_ahrs or self.ahrs_age > c["ahrs_timeout"]
        slot.R, slot.ahrs_ok = self.R, not ahrs_stale
        if m["accel_valid"]:
            if np.all(np.abs(np.array(m["accel"])) <= MAX_ACC):
                slot.acc = np.array(m["accel"])
            else:
                self.count("accel_rejected")
                health |= B["INPUT"]
        slot.prior = [(np.zeros(0), np.zeros((0, 0)))] * 3
        slot.prior = list(slot.prior)
        for a in range(3):
            if self.post[a] is not None:
                slot.prior[a] = self.predict(a, *self.post[a], slot.acc)
        # DVL
        if m["dvl_valid"]:
            vb = np.array(m["dvl"])
            if not (np.all(np.abs(vb) <= MAX_VEL) and 0 <= m["dvl_age"] <= MAX_AGE):
                self.count("dvl_rejected")
                health |= B["INPUT"] | B["DVL_REJECTED"]
            elif "dvl" in self.last and np.array_equal(self.last["dvl"], vb):
                self.count("dvl_stale")
                health |= B["DVL_FROZEN"]
            else:
                self.last["dvl"] = vb
                n = self.back(m["dvl_age"])
                if n is None:
                    self.count("dvl_too_old")
                    health |= B["TOO_OLD"]
                else:
                    j = k - n
                    sj = self.hist[j]
                    if not sj.ahrs_ok:
                        self.count("dvl_rejected")
                        health |= B["DVL_REJECTED"]
                    else:
                        vn = sj.R @ vb
                        r = (c["dvl_std"] + c["dvl_speed_std"] * math.sqrt(vb @ vb)) ** 2
                        gated, ok = False, True
                        for a in range(3):
                            if self.running_at(a, j) and a not in fresh:
                                gated = True
                                s, P = sj.prior[a]
                                if not (vn[a] - s[1]) ** 2 <= c["gate"] ** 2 * (P[1, 1] + r):
                                    ok = False
                        forced = gated and self.run["dvl"] >= c["gate_reset"]
                        if gated and not ok and not forced:
                            self.count("dvl_rejected")
                            self.run["dvl"] += 1
                            health |= B["DVL_REJECTED"]
                        else:
                            if gated:
                                self.run["dvl"] = 0
                            if forced:
                                self.count("dvl_forced")
                                health |= B["DVL_RESET"]
                                sj.dvl = [vn, r, True]
                            elif sj.dvl is not None:
                                self.merge(sj.dvl, vn, r)
                            else:
                                sj.dvl = [vn, r, False]
                            self.count("dvl_fused")
                            self.fused("dvl", m["dvl_age"])
                            jmin = min(jmin, j)
        # depth
        if m["depth_valid"]:
            d = m["depth"]
            rd = c["depth_std"] ** 2
            if not (abs(d) <= MAX_POS and 0 <= m["depth_age"] <= MAX_AGE):
                self.count("depth_rejected")
                health |= B["INPUT"]
            elif "depth" in self.last and self.last["depth"] == d:
                self.count("depth_stale")
                health |= B["DEPTH_FROZEN"]
            else:
                self.last["depth"] = d
                n = self.back(m["depth_age"])
                if n is None:
                    self.count("depth_too_old")
                    health |= B["TOO_OLD"]
                else:
                    j = k - n
                    sb2 = c["depth_bias_std"] ** 2
                    ok = True
                    if self.init_k[2] is None:
                        self.init_axis(2, j, d, rd + sb2, -sb2, sb2)
                        fresh.add(2)
                    elif self.init_k[2] > j:
                        self.count("depth_too_old")
                        health |= B["TOO_OLD"]
                        ok = False
                    elif self.hist[j].depth is not None:
                        self.merge(self.hist[j].depth, d, rd)
                    else:
                        self.hist[j].depth = [d, rd]
                    if ok:
                        self.count("depth_fused")
                        self.fused("depth", m["depth_age"])
                        jmin = min(jmin, j)
        # fix
        given = {a for a in range(3) if m["fix_valid"] & (1 << a)}
        if given:
            fx = m["fix"]
            if not (
                all(abs(fx[a]) <= MAX_POS for a in given)
                and 0 <= m["fix_range"] <= MAX_POS
                and 0 <= m["fix_age"] <= MAX_AGE
            ):
                self.count("fix_rejected")
                health |= B["INPUT"]
            elif (
                "fix" in self.last
                and self.last["fix"][0] == given
                and all(self.last["fix"][1][a] == fx[a] for a in given)
            ):
                self.count("fix_stale")
                health |= B["FIX_FROZEN"]
            else:
                self.last["fix"] = (given, list(fx))
                n = self.back(m["fix_age"])
                if n is None:
                    self.count("fix_too_old")
                    health |= B["TOO_OLD"]
                else:
                    j = k - n
                    sj = self.hist[j]
                    r = [
                        (c["fix_std"][a] + c["fix_range_std"] * m["fix_range"]) ** 2
                        for a in range(3)
                    ]
                    p0 = lambda a: c["init_pos_std"] ** 2 if c["init_pos_std"] > 0 else r[a]  # noqa: E731
                    use: set[int] = set()
                    if self.init_k[0] is None and {0, 1} <= given:
                        for a in (0, 1):
                            self.init_axis(a, j, fx[a], p0(a), 0.0, 0.0)
                        fresh |= {0, 1}
                        use |= {0, 1}
                    if self.init_k[2] is None and 2 in given:
                        self.init_axis(2, j, fx[2], p0(2), 0.0, c["depth_bias_std"] ** 2)
                        fresh.add(2)
                        use.add(2)
                    cand = [a for a in sorted(given) if a not in use and self.running_at(a, j)]
                    gated = [a for a in cand if a not in fresh]
                    ok = True
                    for a in gated:
                        s, P = sj.prior[a]
                        if not (fx[a] - s[0]) ** 2 <= c["gate"] ** 2 * (P[0, 0] + r[a]):
                            ok = False
                    forced = bool(gated) and self.run["fix"] >= c["gate_reset"]
                    if not ok and not forced:
                        self.count("fix_rejected")
                        self.run["fix"] += 1
                        health |= B["FIX_REJECTED"]
                        if use:
                            self.count("fix_fused")
                            self.fused("fix", m["fix_age"])
                            jmin = min(jmin, j)
                    else:
                        if gated:
                            self.run["fix"] = 0
                        if forced:
                            self.count("fix_forced")
                            health |= B["FIX_RESET"]
                        for a in cand:
                            if forced:
                                sj.fix[a] = [fx[a], r[a], True]
                            elif a in sj.fix:
                                self.merge(sj.fix[a], fx[a], r[a])
                            else:
                                sj.fix[a] = [fx[a], r[a], False]
                        if not cand and not use:
                            self.count("fix_too_old")
                            health |= B["TOO_OLD"]
                        else:
                            self.count("fix_fused")
                            self.fused("fix", m["fix_age"])
                            jmin = min(jmin, j)
        # replay, per axis from its own start
        for a in range(3):
            if self.init_k[a] is None:
                continue
            start = max(jmin, self.init_k[a])
            s, P = self.hist[start].prior[a]
            for i in range(start, k + 1):
                s, P = self.apply(self.hist[i], a, s, P)
                if i < k:
                    nxt = self.hist[i + 1]
                    if a in nxt.init:
                        s, P = nxt.prior[a]
                    else:
                        s, P = self.predict(a, s, P, nxt.acc)
                        nxt.prior[a] = (s, P)
            self.post[a] = (s, P)
        self.k += 1
        # output
        for name, bit, to in (
            ("fix", "FIX_STALE", "fix_timeout"),
            ("dvl", "DVL_STALE", "dvl_timeout"),
            ("depth", "DEPTH_STALE", "depth_timeout"),
        ):
            if name not in self.have or self.since[name] > c[to]:
                health |= B[bit]
        if ahrs_stale:
            health |= B["AHRS_STALE"]
        if any(x is None for x in self.post):
            health |= B["NO_INIT"]
        eta, vn, ps, vs = np.zeros(3), np.zeros(3), np.full(3, STD_NONE), np.full(3, STD_NONE)
        for a in range(3):
            if self.post[a] is not None:
                s, P = self.post[a]
                eta[a], vn[a], ps[a], vs[a] = s[0], s[1], math.sqrt(P[0, 0]), math.sqrt(P[1, 1])
        bias = float(self.post[2][0][2]) if self.post[2] is not None else 0.0
        if health & (B["NO_INIT"] | B["AHRS_STALE"]):
            mode = 2
        else:
            sh = math.sqrt(self.post[0][1][0, 0] + self.post[1][1][0, 0])
            svh = math.sqrt(self.post[0][1][1, 1] + self.post[1][1][1, 1])
            slow = sh > c["degraded_std"] or svh > c["degraded_vel_std"]
            mode = 2 if sh > c["invalid_std"] else 1 if slow else 0
        return {
            "eta": np.concatenate([eta, self.att]),
            "nu": np.concatenate([self.R.T @ vn, self.rates]),
            "pos_std": ps,
            "vel_std": vs,
            "depth_bias": bias,
            "health": health,
            "mode": mode,
        }


CFG_FIELDS = [
    "dt",
    "accel_psd",
    "bias_walk_psd",
    "fix_range_std",
    "dvl_std",
    "dvl_speed_std",
    "depth_std",
    "depth_bias_std",
    "init_pos_std",
    "init_vel_std",
    "gate",
    "fix_timeout",
    "dvl_timeout",
    "depth_timeout",
    "ahrs_timeout",
    "degraded_std",
    "invalid_std",
    "degraded_vel_std",
]


def _run(seed: int, steps: int, overrides: dict[str, Any]) -> None:
    from msvctl._core import backend

    be = backend("double")
    ffi, lib = be.ffi, be.lib
    cc = ffi.new("msv_nav_config *")
    assert lib.msv_nav_config_default(cc) == 0
    for key, val in overrides.items():
        if key == "fix_std":
            for i in range(3):
                cc.fix_std[i] = val[i]
        else:
            setattr(cc, key, val)
    cfg = {f: float(getattr(cc, f)) for f in CFG_FIELDS}
    cfg["fix_std"] = [float(cc.fix_std[i]) for i in range(3)]
    cfg["gate_reset"] = int(cc.gate_reset)
    nav = ffi.new("msv_nav *")
    assert lib.msv_nav_init(nav, cc) == 0
    orc = Oracle(cfg)
    rng = np.random.default_rng(seed)
    dt = cfg["dt"]
    vel = np.array([0.4, -0.25, 0.05])
    last: dict[str, Any] | None = None
    worst = 0.0
    jump = np.zeros(3)
    for k in range(steps):
        t = k * dt
        att = np.array([0.05 * math.sin(0.3 * t), 0.04 * math.cos(0.2 * t), 0.5 + 0.03 * t])
        pos = vel * t + np.array([0, 0, 50.0]) + jump
        if k == steps // 2:
            jump = np.array([12.0, -9.0, 0.0])  # a true jump: rejected, then forced in
        m = {
            "ahrs_valid": int(rng.random() < 0.97),
            "att": att + rng.normal(0, 1e-4, 3),
            "rates": np.array([0.0, 0.0, 0.03]) + rng.normal(0, 1e-4, 3),
            "ahrs_age": 0.0,
            "dvl_valid": int(rng.random() < 0.3),
            "dvl": rot(att).T @ vel + rng.normal(0, 0.01, 3),
            "dvl_age": float(rng.uniform(0, 0.3)),
            "depth_valid": int(rng.random() < 0.5),
            "depth": pos[2] + 0.3 + rng.normal(0, 0.05),
            "depth_age": float(rng.uniform(0, 0.1)),
            "fix_valid": 0,
            "fix": [0.0, 0.0, 0.0],
            "fix_age": 0.0,
            "fix_range": 0.0,
            "accel_valid": int(rng.random() < 0.5),
            "accel": rng.normal(0, 0.01, 3),
        }
        if k < 5:
            m["fix_valid"] = 0
        elif rng.random() < 0.06:
            m["fix_valid"] = int(rng.choice([7, 7, 7, 3, 4, 1]))
            lag = float(rng.uniform(0, 2.0))
            m["fix"] = list(pos - vel * lag + rng.normal(0, 0.3, 3) + (rng.random() < 0.1) * 15.0)
            m["fix_age"] = lag
            m["fix_range"] = float(rng.uniform(0, 1500))
        u = rng.random()
        if u < 0.02 and last is not None:
            m = dict(last)
        elif u < 0.04:
            key = rng.choice(
                ["fix", "dvl", "depth", "att", "fix_age", "dvl_age", "accel", "fix_range"]
            )
            bad = float(rng.choice([np.nan, np.inf, -np.inf, 1e12, -1.0]))
            if key in ("fix", "dvl", "att", "accel"):
                m[key] = np.array(m[key], dtype=float).copy()
                m[key][1] = bad
                m[
                    {
                        "fix": "fix_valid",
                        "dvl": "dvl_valid",
                        "att": "ahrs_valid",
                        "accel": "accel_valid",
                    }[key]
                ] = 7 if key == "fix" else 1
            else:
                m[key] = bad
        last = m
        cm = ffi.new("msv_nav_meas *")
        for key in ("fix_valid", "dvl_valid", "depth_valid", "ahrs_valid", "accel_valid"):
            setattr(cm, key, int(m[key]))
        for key in ("fix", "dvl", "att", "rates", "accel"):
            for i in range(3):
                getattr(cm, key)[i] = float(m[key][i])
        for key in ("fix_age", "fix_range", "dvl_age", "depth", "depth_age", "ahrs_age"):
            setattr(cm, key, float(m[key]))
        # the oracle sees exactly the numbers the C sees
        mo = {key: m[key] for key in m}
        for key in ("fix", "dvl", "att", "rates", "accel"):
            mo[key] = [float(getattr(cm, key)[i]) for i in range(3)]
        out = ffi.new("msv_nav_out *")
        assert lib.msv_nav_step(nav, cm, out) == 0
        want = orc.step(mo)
        assert out.health == want["health"], (k, hex(out.health), hex(want["health"]))
        assert out.mode == want["mode"], k
        for key in ("eta", "nu", "pos_std", "vel_std"):
            got = np.array([getattr(out, key)[i] for i in range(len(want[key]))])
            err = np.abs(got - want[key]) / (np.abs(want[key]) + 1.0)
            worst = max(worst, float(err.max()))
            assert err.max() <= 1e-9, (k, key, got, want[key])
        assert abs(out.depth_bias - want["depth_bias"]) <= 1e-9 * (abs(want["depth_bias"]) + 1.0)
    for name, value in orc.n.items():
        assert getattr(nav, name) == value, name
    assert orc.n.get("fix_forced", 0) >= 1 and orc.n.get("fix_too_old", 0) >= 1
    assert orc.n.get("fix_stale", 0) >= 1 and nav.replays > 0
    print(f"seed {seed}: worst relative difference {worst:.2e}, counters {orc.n}")


@pytest.mark.parametrize(
    ("seed", "overrides"),
    [
        (1, {}),
        (2, {"depth_bias_std": 0.0}),
        (3, {"init_pos_std": 2.0, "gate": 3.0, "gate_reset": 3}),
    ],
)
def test_nav_matches_the_documented_equations(seed: int, overrides: dict[str, Any]) -> None:
    _run(seed, 3000, overrides)


if __name__ == "__main__":
    _run(1, 3000, {})

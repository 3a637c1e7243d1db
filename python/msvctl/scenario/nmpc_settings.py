"""The ``[nmpc]`` table of a scenario: the settings of the online NMPC peers
(:mod:`msvctl.control.nmpc`), every key defaulting to ``msvctl/nmpc_defaults.toml``.

Parsed with the rest of the scenario (:mod:`msvctl.scenario.scenario`), below the NMPC
code that uses it, so that the scenario parser does not import the controller.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from importlib import resources
from typing import Any

from msvctl._config import ConfigTable
from msvctl.errors import ConfigError

__all__ = ["NmpcSettings", "parse_nmpc"]

_HESSIANS = ("exact", "limited-memory")
_MU_STRATEGIES = ("adaptive", "monotone")


@dataclasses.dataclass(frozen=True)
class NmpcSettings:
    """The ``[nmpc]`` table of a scenario (every key optional; defaults in
    ``msvctl/nmpc_defaults.toml``).

    Attributes:
        q: weight Q = diag(q) on eta - eta_r (1/m^2 for x y z, 1/rad^2 for the angles),
            6 values; ``None``: the letter's Q = q I of ``[controller] Q``.
        thrust_weight: r, weight on |T / s|^2 (> 0), the regularisation the letter's
            objective (9) lacks.
        thrust_scale: s, N (> 0); ``None``: the vehicle's largest |thrust limit|.
        rk4_substeps: RK4 steps per shooting interval (>= 1).
        max_iter: IPOPT iteration limit per sample (>= 1).
        tol: IPOPT convergence tolerance (> 0), on the scaled NLP.
        hessian: "exact" or "limited-memory" (IPOPT's L-BFGS).
        codegen: true: the NLP's functions as C compiled at -O3 (cached); false: CasADi's
            virtual machine.
        warm_start_duals: also warm-start IPOPT's multipliers from the shifted solution
            (``warm_start_init_point``).
        mu_strategy: IPOPT's barrier update, "adaptive" or "monotone" (IPOPT's default).
    """

    q: tuple[float, ...] | None
    thrust_weight: float
    thrust_scale: float | None
    rk4_substeps: int
    max_iter: int
    tol: float
    hessian: str
    codegen: bool
    warm_start_duals: bool
    mu_strategy: str


@functools.lru_cache(maxsize=1)
def _defaults() -> dict[str, Any]:
    import tomllib

    text = resources.files("msvctl").joinpath("nmpc_defaults.toml").read_text("utf-8")
    return dict(tomllib.loads(text)["nmpc"])


def parse_nmpc(table: Any = None) -> NmpcSettings:
    """Validate an ``[nmpc]`` table (``None``: absent) over the bundled defaults.

    Raises :class:`~msvctl.errors.ConfigError` naming the field (``nmpc.<key>``).
    """
    merged: dict[str, Any] = dict(_defaults())
    if table is not None:
        if not isinstance(table, Mapping):
            raise ConfigError("nmpc", f"must be a table, got {type(table).__name__}")
        merged.update(table)
    c = ConfigTable(merged, "nmpc")
    q = None
    if c.has("q"):
        q = tuple(float(x) for x in c.array("q", (6,), positive=True, scalar_ok=True))
    else:
        c.raw("q", None)
    scale = c.number("thrust_scale", positive=True) if c.has("thrust_scale") else None
    out = NmpcSettings(
        q=q,
        thrust_weight=c.number("thrust_weight", positive=True),
        thrust_scale=scale,
        rk4_substeps=c.integer("rk4_substeps", minimum=1),
        max_iter=c.integer("max_iter", minimum=1),
        tol=c.number("tol", positive=True),
        hessian=c.string("hessian", choices=_HESSIANS),
        codegen=c.boolean("codegen"),
        warm_start_duals=c.boolean("warm_start_duals"),
        mu_strategy=c.string("mu_strategy", choices=_MU_STRATEGIES),
    )
    c.finish()
    return out

"""The wall's closed-form answers: the Young-Laplace stretch of a turgid ring (Eq. 2-3).

A circular wall of n_w neo-Hookean elements (Eq. 2, with the lateral term of Eq. 3) holding a fluid at
pressure P is in equilibrium when its element tension equals the hoop tension,

    G Z0 T0 (lam - 1 / (alpha(lam)^2 lam^5)) = P (lam R0) Z0,

lam the wall's stretch (the same for every element).  ``inputs/prestretch.lmp`` solves the same equation
in the deck, so that a stage-1 state can start from its answer (deck variable ``start``).
"""

from __future__ import annotations

import math

from .params import param


def alpha(lam: float, beta: float | None = None) -> float:
    """Eq. 3: the lateral stretch alpha of a wall element at stretch ``lam`` (beta: axial/hoop ratio)."""
    b = param("beta") if beta is None else beta
    return math.sqrt((b + math.sqrt(b * b - 4.0 * (b - 1.0) / lam**6)) / 2.0)


def young_laplace_stretch(p: float, g: float | None = None, t0: float | None = None, r0: float | None = None,
                          beta: float | None = None) -> float:
    """The stretch lam of the Young-Laplace equilibrium above at pressure ``p`` (Pa), by bisection.

    The defaults are ``inputs/params.lmp``'s G, T0, R0 = D0/2 and beta.  Raises ValueError when the wall
    cannot hold ``p`` (P R0 >= G T0: the tension never catches up with the hoop load).
    """
    g = param("G") if g is None else g
    t0 = param("T0") if t0 is None else t0
    r0 = 0.5 * param("D0") if r0 is None else r0
    if not p * r0 < g * t0:
        raise ValueError(f"pressure {p} Pa: P R0 = {p * r0} N/m must be below G T0 = {g * t0} N/m")
    if p <= 0.0:
        return 1.0
    f = lambda lam: g * t0 * (lam - 1.0 / (alpha(lam, beta) ** 2 * lam**5)) - p * lam * r0
    lo, hi = 1.0, 2.0
    while f(hi) < 0.0:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0.0 else (lo, mid)
    return 0.5 * (lo + hi)

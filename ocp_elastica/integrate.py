"""High-accuracy integration of the Euler–Lagrange ODEs (CasADi cvodes) with s as time.

Used by the shooting initial guess and by the certificate; the right-hand sides come from
:mod:`ocp_elastica.equations`, ϱ(s) from :mod:`ocp_elastica.stiffness`.
"""

from __future__ import annotations

import threading
from functools import lru_cache
from typing import Callable

import casadi as ca
import numpy as np

from .stiffness import Profile

RTOL = 1e-14
ATOL = 1e-14
GUESS_TOL = 1e-13  # rtol = atol of the shooting guesses: a starting point needs no more
# the certificate's rtol = atol for a solve at tol: CERTIFICATE_FACTOR·tol within CERTIFICATE_RANGE, so that its own
# error (its figures against those of an RTOL run) stays ≤ 1e-2·tol (tests/test_certificate_tolerance.py)
CERTIFICATE_FACTOR = 3e-6
CERTIFICATE_RANGE = (RTOL, 1e-9)


def certificate_tolerance(tol: float | None) -> float:
    """rtol = atol of the certificate's cvodes for a solve at ``tol``: clamp(CERTIFICATE_FACTOR·tol, 1e-14,
    1e-9), so :data:`RTOL` for tol ≤ 3.3e-9 (every tol ≤ 1e-11 among them: README, Accuracy); :data:`RTOL`
    without a tol."""
    if tol is None:
        return RTOL
    low, high = CERTIFICATE_RANGE
    return min(max(CERTIFICATE_FACTOR * tol, low), high)


def integrator_text(rtol: float) -> str:
    """The certificate's ``integrator`` text for cvodes at rtol = atol = ``rtol``."""
    return f"cvodes (Adams), rtol = atol = {rtol:.3g}"


INTEGRATOR = integrator_text(RTOL)


def integrate(rhs: Callable, nx: int, profile: Profile, constants: np.ndarray, x0: np.ndarray,
              grid: np.ndarray, rtol: float = RTOL, atol: float = ATOL) -> np.ndarray:
    """Integrate ``x' = rhs(x, ϱ(s), constants)`` from ``x0`` at s = grid[0]; returns the states at
    ``grid`` as an array of shape (len(grid), nx). Raises ``RuntimeError`` (with a short reason) if cvodes
    fails, e.g. for the huge constants of a solve that did not converge. The integrator is built once per
    right-hand side, profile kind and grid (the constants and an analytic profile's parameters are its
    parameters; a table's spline is part of it)."""
    grid = np.asarray(grid, dtype=float)
    if profile.kind == "table":
        F, q = _integrator(rhs, nx, len(constants), profile, tuple(grid), rtol, atol), []
    else:
        F = _shared_integrator(rhs, nx, len(constants), profile.kind, len(profile.params), tuple(grid), rtol, atol,
                               threading.get_ident())
        q = list(profile.params)
    if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(constants))):
        raise RuntimeError("non-finite initial state or constants")
    try:
        out = F(x0=ca.DM(x0), p=ca.DM([*np.asarray(constants, dtype=float), *q]))
    except RuntimeError as exc:
        reason = "CV_TOO_MUCH_WORK" if "TOO_MUCH_WORK" in str(exc) else str(exc).splitlines()[-1]
        raise RuntimeError(f"cvodes failed ({reason})") from None
    xf = np.asarray(out["xf"]).T
    return np.vstack([np.asarray(x0, dtype=float)[None, :], xf])


def _integrator(rhs: Callable, nx: int, nk: int, profile: Profile, grid: tuple, rtol: float, atol: float,
                n_params: int = 0) -> ca.Function:
    """cvodes on ``grid`` for x' = rhs(x, ϱ(s), k), parameters (k, q): ϱ from ``profile`` with its own values
    (``n_params`` 0) or with the ``n_params`` parameters q."""
    sym = profile.symbol
    s, x, k, q = sym.sym("s"), sym.sym("x", nx), sym.sym("k", nk), sym.sym("q", n_params)
    rho = profile.expression(s, q if n_params else ca.DM(profile.params))
    dae = {"t": s, "x": x, "p": ca.vertcat(k, q), "ode": rhs(x, rho, k)}
    # Adams (orders up to 12), not BDF (orders ≤ 5, meant for stiff problems; these are not): README, Certificate
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 200000, "linear_multistep_method": "adams"}
    return ca.integrator("reintegration", "cvodes", dae, grid[0], list(grid[1:]), opts)


@lru_cache(maxsize=64)
def _shared_integrator(rhs: Callable, nx: int, nk: int, kind: str, n_params: int, grid: tuple, rtol: float,
                       atol: float, thread: int) -> ca.Function:
    """:func:`_integrator` of an analytic profile ``kind``, its parameters an input; one per ``thread`` (its
    ident): a cvodes Function called from two threads at once crashes the process (its memory is shared)."""
    return _integrator(rhs, nx, nk, Profile(kind, (0.0,) * n_params), grid, rtol, atol, n_params)

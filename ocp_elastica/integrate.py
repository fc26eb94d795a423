"""High-accuracy integration of the Euler–Lagrange ODEs (CasADi cvodes) with s as time.

Used by the shooting initial guess and by the certificate; the right-hand sides come from
:mod:`ocp_elastica.equations`, ϱ(s) from :mod:`ocp_elastica.stiffness`.
"""

from __future__ import annotations

from typing import Callable

import casadi as ca
import numpy as np

from .stiffness import Profile

RTOL = 1e-14
ATOL = 1e-14
INTEGRATOR = "cvodes (Adams), rtol = atol = 1e-14"
GUESS_TOL = 1e-13  # rtol = atol of the shooting guesses: a starting point needs no more


def integrate(rhs: Callable, nx: int, profile: Profile, constants: np.ndarray, x0: np.ndarray,
              grid: np.ndarray, rtol: float = RTOL, atol: float = ATOL) -> np.ndarray:
    """Integrate ``x' = rhs(x, ϱ(s), constants)`` from ``x0`` at s = grid[0]; returns the states at
    ``grid`` as an array of shape (len(grid), nx). Raises ``RuntimeError`` (with a short reason) if cvodes
    fails, e.g. for the huge constants of a solve that did not converge."""
    sym = profile.symbol
    s = sym.sym("s")
    x = sym.sym("x", nx)
    k = sym.sym("k", len(constants))
    rho = profile.expression(s, ca.DM(profile.params))
    dae = {"t": s, "x": x, "p": k, "ode": rhs(x, rho, k)}
    grid = np.asarray(grid, dtype=float)
    # Adams (orders up to 12), not BDF (orders ≤ 5, meant for stiff problems; these are not): README, Certificate
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": 200000, "linear_multistep_method": "adams"}
    F = ca.integrator("reintegration", "cvodes", dae, float(grid[0]), grid[1:], opts)
    if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(constants))):
        raise RuntimeError("non-finite initial state or constants")
    try:
        out = F(x0=ca.DM(x0), p=ca.DM(constants))
    except RuntimeError as exc:
        reason = "CV_TOO_MUCH_WORK" if "TOO_MUCH_WORK" in str(exc) else str(exc).splitlines()[-1]
        raise RuntimeError(f"cvodes failed ({reason})") from None
    xf = np.asarray(out["xf"]).T
    return np.vstack([np.asarray(x0, dtype=float)[None, :], xf])

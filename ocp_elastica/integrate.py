"""High-accuracy integration of the Euler–Lagrange ODEs (CasADi cvodes) with s as time.

Used by the shooting initial guess and by the certificate; the right-hand sides come from
:mod:`ocp_elastica.equations`, ϱ(s) from :mod:`ocp_elastica.stiffness`.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Callable

import casadi as ca
import numpy as np

from .equations import Buffered
from .stiffness import Profile

RTOL = 1e-14
ATOL = 1e-14
GUESS_TOL = 1e-13  # rtol = atol of the shooting guesses: a starting point needs no more
GUESS_STEPS = 500  # cvodes steps at most between two of a shooting guess's 2001 samples: one that needs more winds
# too fast for any mesh to follow, and absurd constants (a = 1e6) otherwise cost minutes before the input error
MAX_STEPS = 200000  # cvodes steps at most between two output points of the certificate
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
              grid: np.ndarray, rtol: float = RTOL, atol: float = ATOL, max_steps: int = MAX_STEPS) -> np.ndarray:
    """Integrate ``x' = rhs(x, ϱ(s), constants)`` from ``x0`` at s = grid[0]; returns the states at
    ``grid`` as an array of shape (len(grid), nx). Raises ``RuntimeError`` (with a short reason) if cvodes
    fails, e.g. for the huge constants of a solve that did not converge, or needs more than ``max_steps`` steps
    between two points of ``grid`` (``CV_TOO_MUCH_WORK``). The integrator is built once per
    right-hand side, profile kind and grid (the constants and an analytic profile's parameters are its
    parameters; a table's spline is part of it); an analytic profile's grid c·g₀ reuses the one of g₀
    (:func:`_shared_integrator`)."""
    grid = np.asarray(grid, dtype=float)
    if profile.kind == "table":
        F, q = Buffered(_integrator(rhs, nx, len(constants), profile, tuple(grid), rtol, atol,
                                    max_steps=max_steps)), []
    else:
        F, scale = _shared_integrator(rhs, nx, len(constants), profile.kind, len(profile.params), grid, rtol, atol,
                                      max_steps)
        q = [*profile.params, scale]
    if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(constants))):
        raise RuntimeError("non-finite initial state or constants")
    try:  # through the buffer interface: the inputs (x0, z0, p, …) and xf (nx × len(grid) − 1) without DM
        xf = F(x0, (), [*np.asarray(constants, dtype=float), *q])[0].reshape(len(grid) - 1, nx)
    except RuntimeError as exc:
        reason = (f"CV_TOO_MUCH_WORK: more than {max_steps} steps between two of its {len(grid)} points"
                  if "TOO_MUCH_WORK" in str(exc) else str(exc).splitlines()[-1])
        raise RuntimeError(f"cvodes failed ({reason})") from None
    return np.vstack([np.asarray(x0, dtype=float)[None, :], xf])


def _integrator(rhs: Callable, nx: int, nk: int, profile: Profile, grid: tuple, rtol: float, atol: float,
                n_params: int = 0, scaled: bool = False, max_steps: int = MAX_STEPS) -> ca.Function:
    """cvodes on ``grid`` for x' = rhs(x, ϱ(s), k), parameters (k, q): ϱ from ``profile`` with its own values
    (``n_params`` 0) or with the ``n_params`` parameters q. ``scaled``: one more parameter c, the ODE in t = s/c,
    dx/dt = c·rhs(x, ϱ(ct), k), so that the outputs at ``grid`` are the states at c·``grid`` (c = 1: the unscaled
    ODE, the same floating-point operations)."""
    sym = profile.symbol
    s, x, k, q = sym.sym("s"), sym.sym("x", nx), sym.sym("k", nk), sym.sym("q", n_params)
    c = sym.sym("c", 1 if scaled else 0)
    at = c * s if scaled else s
    rho = profile.expression(at, q if n_params else ca.DM(profile.params))
    ode = rhs(x, rho, k)
    dae = {"t": s, "x": x, "p": ca.vertcat(k, q, c), "ode": c * ode if scaled else ode}
    # Adams (orders up to 12), not BDF (orders ≤ 5, meant for stiff problems; these are not): README, Certificate
    # SUNDIALS's own messages ("mxstep steps taken before reaching tout") off: a failure is a RuntimeError,
    # worded by integrate()
    opts = {"abstol": atol, "reltol": rtol, "max_num_steps": max_steps, "linear_multistep_method": "adams",
            "disable_internal_warnings": True}
    return ca.integrator("reintegration", "cvodes", dae, grid[0], list(grid[1:]), opts)


SCALE_REACH = 0.1
"""Within :func:`rescaling` (a Solver's re-solve), a grid c·g₀ with |c − 1| ≤ SCALE_REACH reuses the integrator
built for g₀ (a re-solve's new length L moves the certificate grid s = Lσ: 1.3 ms of building saved), integrating
the time-scaled ODE; farther, a new one."""
SHARED = 64
"""Integrators kept (the least recently used dropped)."""
_shared: list[tuple[tuple, np.ndarray, Buffered]] = []
_shared_lock = threading.Lock()
_scope = threading.local()  # .rescaling: whether this thread is inside rescaling()


@contextmanager
def rescaling(allowed: bool = True) -> Iterator[None]:
    """Within it (in this thread; ``allowed`` False: as outside), a grid that is a scaled copy of one integrated
    before may reuse that integrator, time-scaled (:func:`_shared_integrator`): for a Solver's re-solves, whose
    answers depend on the solve before them anyway (their warm start). Outside, only the very same grid reuses
    one, so that a cold solve's certificate and shooting guess are bit for bit those of a fresh process, whatever
    the process integrated before."""
    before = getattr(_scope, "rescaling", False)
    _scope.rescaling = allowed
    try:
        yield
    finally:
        _scope.rescaling = before


def _shared_integrator(rhs: Callable, nx: int, nk: int, kind: str, n_params: int, grid: np.ndarray, rtol: float,
                       atol: float, max_steps: int = MAX_STEPS) -> tuple[Buffered, float]:
    """(:func:`_integrator` of an analytic profile ``kind`` as :class:`~ocp_elastica.equations.Buffered`, its
    parameters an input, time-scaled; the scale c) for
    ``grid``: the one built for the same grid g₀ (c = 1), or, within :func:`rescaling`, for a grid g₀ with
    ``grid`` = c·g₀ (to 8 ulp; |c − 1| ≤ :data:`SCALE_REACH`), else a new one (c = 1). One per thread: a cvodes
    Function called from two threads at once crashes the process (its memory is shared)."""
    key = (rhs, nx, nk, kind, n_params, len(grid), rtol, atol, max_steps, threading.get_ident())
    size = float(np.max(np.abs(grid)))
    scaled = getattr(_scope, "rescaling", False)
    with _shared_lock:
        for i, (other, base, F) in enumerate(_shared):
            if other != key:
                continue
            if not scaled:
                if np.array_equal(grid, base):
                    _shared.insert(0, _shared.pop(i))
                    return F, 1.0
                continue
            c = grid[-1] / base[-1] if base[-1] != 0 else math.nan
            if abs(c - 1.0) <= SCALE_REACH and np.all(np.abs(grid - c * base) <= 8 * np.finfo(float).eps * size):
                _shared.insert(0, _shared.pop(i))
                return F, float(c)
    F = Buffered(_integrator(rhs, nx, nk, Profile(kind, (0.0,) * n_params), tuple(grid), rtol, atol, n_params,
                             scaled=True, max_steps=max_steps))
    with _shared_lock:
        _shared.insert(0, (key, grid.copy(), F))
        del _shared[SHARED:]
    return F, 1.0

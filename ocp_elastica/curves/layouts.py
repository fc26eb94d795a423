"""How a solution of each dimension is laid out in the outputs (export columns, figure panels): a small
descriptor per dimension, reachable from :func:`layout_for` — the outputs' only dimension dispatch. It reads
nothing but the dimension, so a solution loaded from JSON (no problem object, no CasADi) has one too."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class Layout:
    """The output layout of a curve in R^``dimension``.

    ``in_plane``: drawn in its plane (one planar view, the inflection points) and held by the planar-only
    export formats; ``curvature_columns`` the CSV names of the curvature and ``curvature_shape`` its shape per
    sample; ``curvature_note`` the CSV header's line about it; ``curvature_label`` the figure panel's label;
    ``magnitude(curvature)`` |κ| per sample (n), 1/length; ``figure_size`` in inches; ``conventions`` the sign
    conventions, as written to a solution's ``conventions``; ``certificate_keys`` the certificate's figures of
    this dimension in the JSON (:meth:`~ocp_elastica.certificate.Certificate.to_json`)."""

    dimension: int
    in_plane: bool
    curvature_columns: tuple[str, ...]
    curvature_shape: tuple[int, ...]
    curvature_note: str
    curvature_label: str
    magnitude: Callable[[np.ndarray], np.ndarray]
    figure_size: tuple[float, float]
    conventions: str
    certificate_keys: tuple[str, ...]


PLANAR = Layout(2, True, ("kappa",), (),
                "kappa = signed curvature (1/length), T' = kappa J T with J the +90° rotation",
                "κ(s) [1/length]", np.abs, (13, 6.6),
                "arc length s; T = γ'; planar: T' = κ JT (J = +90° rotation), ϱκ = −⟨Ja, γ⟩ + c, "
                "Λ = ½ϱκ² − ⟨a, T⟩; B = ½∫ϱ|T'|² ds; mechanics: a = force on the rod at s = 0 (−a at s = L), "
                "ϱκ = bending moment about +e₃ on the part before s (the moment on the rod at s = L, −ϱκ(0) at "
                "s = 0), c = that moment about the origin (ϱκ(0) when γ(0) = 0), axial tension −⟨a, T⟩, dB/dL = −Λ(L)", ("turning_number",))
SPATIAL = Layout(3, False, ("kappa1", "kappa2"), (2,),
                 "kappa1, kappa2 = curvature function in the parallel frame N = (U, T×U), T' = −N kappa (1/length)",
                 "|κ|(s) [1/length]", lambda curvature: np.linalg.norm(curvature, axis=1), (13, 7.4),
                 "arc length s; T = γ'; space: ϱγ'' = (a×γ + b)×γ' (condition 4), μ = ⟨a×γ + b, T⟩, "
                 "ϱ T×T' = a×γ + b − μT, Λ = ½ϱ|T'|² + ⟨a, T⟩; curvature (κ₁, κ₂) = (−⟨T', U⟩, −⟨T', T×U⟩) in a "
                 "parallel frame U; B = ½∫ϱ|T'|² ds; mechanics: a = force on the rod at s = L (−a at s = 0; the "
                 "2-D a's opposite), a×γ + b = ϱT×T' + μT = moment on the part before s (the moment on the rod "
                 "at s = L), b = that moment about the origin, μ = twisting moment = dB/dh, axial tension ⟨a, T⟩, "
                 "dB/dL = −Λ(L)", ("holonomy", "mu_drift"))


def layout_for(dimension: int) -> Layout:
    """The layout of a solution of ``dimension`` (2 or 3; anything else raises ValueError)."""
    layouts = {2: PLANAR, 3: SPATIAL}
    if isinstance(dimension, bool) or dimension not in layouts:
        raise ValueError(f"expected 2 or 3, got {dimension!r}")
    return layouts[dimension]

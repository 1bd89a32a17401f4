"""The parabolic slider forms of the curved predictions (:mod:`clrough.evt.curved`), and the
Gauss-Legendre quadrature over the slider's square that both predictions use.

Lengths are in ``lambda0``, heights in ``Rq*``. A form of radius ``R_tilde = R Rq*/lambda0**2``
raises the slider point at ``(x1, x2)`` from its apex (the square's centre) by the sag
``s = (k1 x1**2 + k2 x2**2)/2`` with curvatures ``k = 1/R_tilde`` (or 0): ``sphere`` (both),
``cylinder-x`` (axis along x, the sliding direction: ``k1 = 0``), ``cylinder-y`` (``k2 = 0``),
``flat`` (neither). The derivation: ``docs/curved.md``, section Theory.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, real

FORMS = ("flat", "sphere", "cylinder-x", "cylinder-y")
"""The slider forms the curved predictions know (those of ``clrough simulate --slider-form``
with a parabolic sag)."""

NODES = 48
"""Gauss-Legendre nodes per axis of each quadrature."""
SAG_CUT = 14.0
"""Sag (Rq*) beyond ``max(0, -y)`` past which the integrands are dropped: the Gaussian factor
``exp(-(y + s)**2/2)`` is then below ``exp(-98)`` of its value at the apex."""

CHUNK = 64
"""Levels per block of the area quadrature."""

SLOPE_CUT = 40.0
"""``-log`` of the slope factor of the Euler-characteristic integrands where they are cut."""

_T, _W = np.polynomial.legendre.leggauss(NODES)
_T, _W = 0.5 * (_T + 1.0), 0.5 * _W  # on [0, 1]


@dataclass(frozen=True)
class SliderForm:
    """A parabolic slider form on the square ``[-L/2, L/2]**2`` (lambda0), apex at its centre.

    Parameters
    ----------
    L : float
        Side of the square, ``L_tilde`` (lambda0).
    k1, k2 : float
        Curvatures of the sag along x (sliding) and y, 1/lambda0 in units of Rq*/lambda0**2
        (``1/R_tilde`` or 0).
    """

    L: float
    k1: float
    k2: float

    @classmethod
    def of(cls, form: str, L_tilde: float, R_tilde: float | None = None) -> SliderForm:
        """The form by its name (:data:`FORMS`), its radius ``R_tilde`` (needless for
        ``flat``) and the square's side ``L_tilde``; a ParameterError naming the bad one."""
        if form not in FORMS:
            raise ParameterError("slider_form", "one of " + ", ".join(FORMS), form)
        L = real(L_tilde, "L_tilde", "a finite number > 0", lambda v: v > 0)
        if form == "flat":
            return cls(L, 0.0, 0.0)
        k = 1.0 / real(R_tilde, "R_tilde", "a finite number > 0", lambda v: v > 0)
        return cls(L, 0.0 if form == "cylinder-x" else k, 0.0 if form == "cylinder-y" else k)

    @property
    def h(self) -> float:
        """Half the side (lambda0)."""
        return 0.5 * self.L

    def sag(self, x1: np.ndarray, x2: np.ndarray) -> np.ndarray:
        """``s(x1, x2)`` (Rq*) at in-plane positions from the apex (lambda0)."""
        return 0.5 * (self.k1 * x1**2 + self.k2 * x2**2)

    def reach(self, k: float, y: np.ndarray, lambda2: float | None = None) -> np.ndarray:
        """Half-width along an axis of curvature ``k`` beyond which the integrands vanish:
        where the sag exceeds ``max(0, -y) + SAG_CUT``, or (``lambda2`` given: an integrand
        with the factor ``exp(-(k x)**2/(2 lambda2))``) where that factor is below
        ``exp(-SLOPE_CUT)``, or the square's edge."""
        if k == 0.0:
            return np.full(y.shape, self.h)
        out = np.minimum(self.h, np.sqrt(2.0 * (np.maximum(0.0, -y) + SAG_CUT) / k))
        return out if lambda2 is None else np.minimum(out, np.sqrt(2 * lambda2 * SLOPE_CUT) / k)

    def area_integral(
        self,
        f: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray],
        y: np.ndarray,
        lambda2: float | None = None,
    ) -> np.ndarray:
        """``int f(y, x1, x2) d^2x`` over the square for each level ``y`` (1-D array),
        ``f`` even in ``x1`` and ``x2`` (4 times the quadrant), broadcasting over
        ``(y, x1, x2)`` of shapes ``(n, 1, 1)``, ``(n, NODES, 1)`` and ``(n, 1, NODES)``;
        ``f`` may stack several integrands on leading axes (the result's leading axes);
        ``lambda2``: as :meth:`reach`."""
        parts = []
        for start in range(0, y.size, CHUNK):  # bounded memory: CHUNK * NODES**2 values
            part = y[start : start + CHUNK]
            a1 = self.reach(self.k1, part, lambda2)[:, None]
            a2 = self.reach(self.k2, part, lambda2)[:, None]
            x1, x2 = a1 * _T, a2 * _T
            w = (a1 * _W)[:, :, None] * (a2 * _W)[:, None, :]
            values = f(part[:, None, None], x1[:, :, None], x2[:, None, :])
            parts.append(4.0 * np.sum(w * values, axis=(-2, -1)))
        return np.concatenate(parts, axis=-1)

    def edge_integral(
        self,
        f: Callable[[np.ndarray, np.ndarray], np.ndarray],
        k: float,
        y: np.ndarray,
        lambda2: float | None = None,
    ) -> np.ndarray:
        """``int f(y, t) dt`` along an edge whose tangential curvature is ``k``, ``t`` from
        the edge's midpoint, ``f`` even in ``t``; shapes ``(n, 1)`` and ``(n, NODES)``, leading
        axes as :meth:`area_integral`."""
        a = self.reach(k, y, lambda2)[:, None]
        return 2.0 * np.sum(a * _W * f(y[:, None], a * _T), axis=-1)

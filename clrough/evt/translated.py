r"""The Euler-characteristic prediction of ``d0_tilde`` for translated (non-Gaussian) fields:
the Gaussian kinematic formula for a function of two Gaussian fields (Taylor, *Ann. Prob.* 34
(2006) 122; Adler & Taylor, *Random Fields and Geometry*, 2007, Thm 15.9.5), turned into a
distribution by the Poisson clumping heuristic as :class:`clrough.evt.EulerCharacteristic`.
The derivation and where it holds: ``docs/nongaussian.md``, section Theory.

The composite ``d = Q1(g1) + Q2(g2)`` is a smooth function ``F`` of two independent,
unit-variance Gaussian fields of one covariance (the track's and the slider's: ``Qi`` are
their increasing quantile maps, :meth:`clrough.evt.heights.Marginal.quantile`), so its
excursion set above ``y`` is ``(g1, g2)^-1(D_y)`` with ``D_y = {(a, b): F(a, b) > y}`` and

    E chi(y) = M0(y) + L1 M1(y)/sqrt(2 pi) + L2 M2(y)/(2 pi),

``L1 = 2 L sqrt(lambda2)``, ``L2 = L**2 lambda2`` (the square slider in the Gaussian fields'
metric; a rectangle in an anisotropic one: :meth:`TranslatedEC.rectangle`), and ``Mj`` the
Gaussian Minkowski functionals of ``D_y``: ``M0 = P(d > y)``,
``M1 = int_{dD} phi2 ds``, ``M2 = int_{dD} phi2 (kappa - <x, n>) ds`` (``n`` the outward
normal of ``D_y``, ``kappa`` the curvature of its boundary). Parametrised by ``a``, with
``x2 = y - Q1(a)`` and ``b = Q2^-1(x2)``:

    M1 = int phi(a) f2(x2) |grad F| da,
    M2 = int phi(a) f2(x2) [a Q1' + b Q2' - (Q1'' Q2'**2 + Q2'' Q1'**2)/|grad F|**2] da,

``|grad F|**2 = Q1'(a)**2 + Q2'(b)**2``. With ``Qi`` linear (Gaussian heights) it is
``EulerCharacteristic`` exactly.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline
from scipy.special import ndtri
from scipy.stats import norm

from ..errors import ParameterError
from .composite import RESOLVE, CompositeHeights, Gridded
from .euler import LAMBDA2_TILDE, lipschitz_killing
from .heights import Translated

log = logging.getLogger(__name__)

A_RANGE = 12.0
"""The boundary integrals run over ``|a| <= A_RANGE`` (phi(12) ~ 1e-32)."""
A_NODES = 1600
"""Composite Gauss-Legendre nodes over ``a`` (8 per panel)."""
Y_NODES = 200
"""Levels at which ``E chi`` is computed (then a cubic spline of ``log E chi``)."""
H = 1e-4
"""Step of the central differences giving ``Q''`` (relative error ~ H**2)."""


def _gauss_legendre(lo: float, hi: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(8)
    edges = np.linspace(lo, hi, n // 8 + 1)
    half = 0.5 * np.diff(edges)
    nodes = (0.5 * (edges[1:] + edges[:-1]))[:, None] + half[:, None] * x
    return nodes.ravel(), (half[:, None] * w).ravel()


def _slope(m: Translated, z: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
    """``Q'(z) = phi(z)/f(Q(z))``."""
    x = m.quantile(z) if x is None else x
    with np.errstate(divide="ignore", invalid="ignore"):
        return norm.pdf(z) / m.pdf(x)


def _curvature(m: Translated, z: np.ndarray) -> np.ndarray:
    """``Q''(z)`` by central differences of ``Q'`` (not finite where ``Q'`` is not: left
    out of the boundary integrals by :func:`minkowski`)."""
    with np.errstate(invalid="ignore"):
        return (_slope(m, z + H) - _slope(m, z - H)) / (2 * H)


def minkowski(
    track: Translated, slider: Translated, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``M1(y)`` and ``M2(y)`` of ``D_y`` (module docstring), for an array of levels."""
    a, w = _gauss_legendre(-A_RANGE, A_RANGE, A_NODES)
    x1 = track.quantile(a)
    d1, c1 = _slope(track, a, x1), _curvature(track, a)
    x2 = np.asarray(y, dtype=float)[:, None] - x1[None, :]
    f2 = slider.pdf(x2)
    sf2, cdf2 = slider.sf(x2), slider.cdf(x2)
    with np.errstate(divide="ignore", invalid="ignore"):
        b = np.where(sf2 < 0.5, -ndtri(sf2), ndtri(cdf2))
        d2 = norm.pdf(b) / f2
        c2 = _curvature(slider, b)
        grad2 = d1**2 + d2**2
        m1 = f2 * np.sqrt(grad2)
        m2 = f2 * (a * d1 + b * d2 - (c1 * d2**2 + c2 * d1**2) / grad2)
    ok = np.isfinite(b) & (f2 > 0) & np.isfinite(m1) & np.isfinite(m2)
    weight = w * norm.pdf(a)
    return (np.where(ok, m1, 0.0) @ weight, np.where(ok, m2, 0.0) @ weight)


class TranslatedEC(Gridded):
    """The EC prediction of ``d0_tilde`` for translated heights (module docstring): Poisson
    variant, ``P(d0_tilde <= y) = exp(-E chi(y))`` above ``y_+``, the level below which
    ``E chi`` stops decreasing, the remaining mass an atom at ``y_+``.

    Parameters
    ----------
    track, slider : Translated
        Outward heights of the two bodies, units of d0's unit.
    L_tilde : float
        Slider side over ``lambda0``.
    lambda2 : float, optional
        Gradient variance per component of the underlying unit-variance Gaussian fields per
        ``lambda0**-2`` (default ``pi**2/2``: Gaussian fields of the PSD that sets
        ``lambda0``).
    composite : CompositeHeights, optional
        The composite of the two (for ``M0`` and the grid); default computed.
    """

    def __init__(
        self,
        track: Translated,
        slider: Translated,
        L_tilde: float,
        lambda2: float = LAMBDA2_TILDE,
        composite: CompositeHeights | None = None,
    ) -> None:
        if not (np.isscalar(L_tilde) and np.isfinite(L_tilde) and L_tilde > 0):
            raise ParameterError("L_tilde", "a finite number > 0", L_tilde)
        self._build(
            track, slider, 2.0 * L_tilde * np.sqrt(lambda2), L_tilde**2 * lambda2, composite
        )

    @classmethod
    def rectangle(
        cls,
        track: Translated,
        slider: Translated,
        Lx: float,
        Ly: float,
        gradient_covariance: ArrayLike,
        composite: CompositeHeights | None = None,
    ) -> TranslatedEC:
        """The prediction over an ``Lx`` x ``Ly`` slider (sides along x and y) of fields
        possibly anisotropic: ``gradient_covariance`` the 2 x 2 covariance of the gradient of
        the underlying unit-variance Gaussian fields (1/length**2, the lengths of ``Lx``,
        ``Ly``), ``L1``, ``L2`` the rectangle's (:func:`clrough.evt.euler.lipschitz_killing`,
        as :meth:`EulerCharacteristic.rectangle`). A square of ``lambda2 I`` is ``cls(track,
        slider, L, lambda2)``."""
        self = cls.__new__(cls)
        self._build(track, slider, *lipschitz_killing(Lx, Ly, gradient_covariance), composite)
        return self

    def on(self, composite: CompositeHeights) -> TranslatedEC:
        """The same prediction on another grid of the same composite."""
        other = type(self).__new__(type(self))
        other._build(self.track, self.slider, self.L1, self.L2, composite)
        return other

    def _build(
        self,
        track: Translated,
        slider: Translated,
        L1: float,
        L2: float,
        composite: CompositeHeights | None,
    ) -> None:
        """``E chi`` on the composite's grid, from the slider's ``L1`` and ``L2``."""
        self.L1, self.L2 = float(L1), float(L2)
        comp = CompositeHeights(track, slider) if composite is None else composite
        self.track, self.slider, self.composite = track, slider, comp
        # E chi peaks above the median (a windowed composite: above its window's start)
        lo = max(float(np.interp(0.5, comp.F, comp.edges)), float(comp.edges[2]))
        hi = float(np.interp(1e-14, comp.S[::-1], comp.edges[::-1]))
        nodes = np.linspace(lo, hi, Y_NODES)
        ec = self.expected_ec(nodes)
        peak = int(np.argmax(ec))
        if not np.all(ec[peak:] > 0):
            raise ArithmeticError("E chi not positive above its peak")
        spline = CubicSpline(nodes[peak:], np.log(ec[peak:]))
        edges = comp.edges[(comp.edges >= nodes[peak]) & (comp.edges <= hi)]
        self.y_plus = float(edges[0])
        log_ec = spline(edges)
        F = np.exp(-np.exp(log_ec))
        Gridded.__init__(self, edges, F, -np.expm1(-np.exp(log_ec)))

    def expected_ec(self, y: np.ndarray) -> np.ndarray:
        """``E chi`` of the composite's excursion set above ``y`` over the slider."""
        m1, m2 = minkowski(self.track, self.slider, np.asarray(y, dtype=float))
        return self.composite.sf(y) + self.L1 * m1 / np.sqrt(2 * np.pi) + self.L2 * m2 / (2 * np.pi)


def resolved_ec(ec: TranslatedEC) -> TranslatedEC:
    """``ec`` on a grid fine enough for it: as it is, or, where its std is below ``RESOLVE``
    of its composite's steps (bounded heights pinned at their top), on a composite of step
    std/``RESOLVE`` over the window above its ``1e-12`` quantile (as
    :func:`clrough.evt.composite.resolved` for the EVT)."""
    comp = ec.composite
    if ec.std() >= RESOLVE * comp.step:
        return ec
    step = max(ec.std(), 1e-3 * comp.step) / RESOLVE
    above = float(ec.ppf(1e-12)) - 4 * comp.step
    return ec.on(CompositeHeights(ec.track, ec.slider, step, above=above))


def ec_summary(build: Callable[[], TranslatedEC]) -> dict[str, float]:
    """Mean, std and skewness of :func:`resolved_ec` of ``build()``; NaN, with a warning,
    where ``E chi`` is not positive above its peak (heights at the edge of Johnson's family,
    nearly two-valued: no excursion-set tail for the heuristic to stand on)."""
    try:
        ec = resolved_ec(build())
    except ArithmeticError as error:
        log.warning("the Euler-characteristic prediction of these heights is undefined: %s", error)
        return dict.fromkeys(("mean", "std", "skew"), float("nan"))
    return ec.summary()

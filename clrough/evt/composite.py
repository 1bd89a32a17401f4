r"""The non-Gaussian EVT: the maximum of ``N`` independent composite heights.

The composite height at a point of the slider is ``d = z_track(x + u) - z_slider(x)``, the
track's outward height plus the slider's outward height (the slider seen from the track is
minus its outward heights: ``z_slider = -X_slider``), so ``d = X_track + X_slider`` of two
independent bodies and its density is the convolution of their marginals
(:mod:`clrough.evt.heights`). For ``simulate``'s translated fields, the track is ``T(g1)``
and the slider seen from the track ``-T(-g2)``, so ``d = T(g1) + T(-g2)``: two independent
copies of ``T(g)`` (``-g2`` has the law of ``g2``), each of rms ``Rq``, ``d`` in units of
``Rq* = sqrt(2) Rq``.

:class:`CompositeHeights` computes it on a grid: each marginal's exact bin masses
(differences of its ``cdf``, of its ``sf`` above the median, so the upper tail keeps its
relative accuracy) on a common lattice of step ``step``, the tails beyond the
``1e-20``-quantiles kept in the end bins; the masses of the sum by a discrete convolution
(``scipy.signal.fftconvolve``: its round-off, about ``1e-17`` absolute per bin, limits the
composite's tails to ``sf >~ 1e-14``, far below what the moments of the maximum of ``N <~
1e8`` points feel; negative round-off is set to 0); the composite density is
piecewise constant in each bin (the sum of the binned heights plus a uniform jitter of one
bin). Atoms (clipped, plateau heights) are kept. The grid's error in the moments is
``O(step**2)`` (Sheppard's corrections: the variance of the composite is high by
``step**2/4``): at the default step ``1e-3`` Rq*, about ``1e-7`` relative.

Heavy upper tails (measured heights whose generalised Pareto shape xi is positive): for the
maximum of ``N`` the grid ends at each marginal's ``1 - TOP/N`` quantile (not its
``1 - 1e-20``: at xi = 0.3 that is ~1e6 Rq* away, and the bins would be coarser than the
maximum's spread), and the maximum's moments add the part beyond the grid's top ``Y`` by
quadrature, ``E[g(M)] = E[g(min(M, Y))] + int_Y^inf g'(y) P(M > y) dy``, with
``P(M > y) = 1 - (1 - P(d > y))**N`` and, that far out, ``P(d > y)`` the one-big-jump
``sf_track(y - median_slider) + sf_slider(y - median_track)`` (exact to first order for
such tails; light tails leave out less than ``2 TOP`` of the maximum, and nothing is
added). The k-th moment of the maximum is infinite for ``k xi >= 1``: the mean, std or
skewness is then ``inf`` (or ``nan``, ``inf/inf``), not a number the grid happens to give.

:class:`MaxComposite` is then ``G(y) = F_c(y)**N`` (the paper's Eq. eq_pdf with the
composite's cdf for ``Phi``), ``N = (4/pi) L_tilde**2``, optionally shifted by the paper's
``+1/2`` (in Rq*, the same shift as ``EVT+1/2``: with Gaussian heights it is ``MaxGaussian(N,
0.5)``). Its moments are sums over the grid's bins (midpoints), not quadratures.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import quad
from scipy.signal import fftconvolve

from ..errors import ParameterError
from .base import Distribution, check_N
from .heights import Marginal

STEP = 1e-3
"""Default grid step of the composite (units of d0's unit, Rq*)."""
TAIL_CUT = 1e-20
"""Each marginal's grid ends at its ``TAIL_CUT`` and ``1 - TAIL_CUT`` quantiles (the mass
beyond lies in the end bins)."""
MAX_BINS = 60_000
"""Bins per marginal at most: a wider range coarsens the step."""
T_MAX = 150.0
"""The quadrature beyond the grid's top ``Y`` stops at ``Y + |Y| e**T_MAX``: past it a
finite moment's integrand is below ``e**(-T_MAX (1/xi - k))`` of its start."""
TOP = 1e-8
"""For the maximum of ``N``, each marginal's grid ends at its ``1 - TOP/N`` quantile: the
maximum passes the grid's top with probability below ``2 TOP``."""


def _masses(marginal: Marginal, edges: np.ndarray) -> np.ndarray:
    """Bin masses between ``edges``, the first and last bins open to -inf and +inf; from the
    cdf below the median and the sf above it (no cancellation in either tail)."""
    inner = edges[1:-1]
    F, S = marginal.cdf(inner), marginal.sf(inner)
    low = np.concatenate(([0.0], F, [1.0]))
    high = np.concatenate(([1.0], S, [0.0]))
    use_sf = np.concatenate(([False], S < 0.5, [True]))
    m_low, m_high = np.diff(low), -np.diff(high)
    return np.maximum(np.where(use_sf[:-1] & use_sf[1:], m_high, m_low), 0.0)


class CompositeHeights:
    """The distribution of ``d = X_track + X_slider`` on a grid (module docstring).

    Parameters
    ----------
    track, slider : Marginal
        The two bodies' outward heights (units of d0's unit).
    step : float, optional
        Grid step (coarsened if a marginal would need more than ``MAX_BINS`` bins).
    above : float, optional
        Only ``d > above`` is wanted: each marginal's grid starts at ``above`` minus the
        other's top (its mass below in the first bin), so a fine step costs only the
        window; ``F`` and ``S`` are then exact (to the grid) from ``above + 2 step`` up.
    top : float, optional
        Each marginal's grid ends at its ``1 - top`` quantile (the mass above in the last
        bin); beyond the composite's grid, :meth:`tail_sf`.

    Attributes
    ----------
    edges : array
        Bin edges, uniform, step ``step``.
    mass : array
        Bin masses (sum 1).
    F, S : array
        ``P(d <= edge)``, ``P(d > edge)`` at the edges (``S`` summed from the top).
    """

    def __init__(
        self,
        track: Marginal,
        slider: Marginal,
        step: float = STEP,
        above: float | None = None,
        top: float = TAIL_CUT,
    ) -> None:
        if not (np.isfinite(step) and step > 0):
            raise ParameterError("step", "a finite number > 0", step)
        self.marginals = (track, slider)
        ranges = [(m.quantile_range(TAIL_CUT)[0], m.quantile_range(top)[1]) for m in self.marginals]
        if above is not None:
            (lo1, hi1), (lo2, hi2) = ranges
            ranges = [(max(lo1, above - hi2), hi1), (max(lo2, above - hi1), hi2)]
        step = max(step, max(hi - lo for lo, hi in ranges) / MAX_BINS)
        grids = [
            step * np.arange(np.floor(lo / step) - 1, np.ceil(hi / step) + 2) for lo, hi in ranges
        ]
        masses = [_masses(m, g) for m, g in zip((track, slider), grids)]
        self.step = step
        self.mass = np.maximum(fftconvolve(*masses), 0.0)
        self.mass /= self.mass.sum()
        start = grids[0][0] + grids[1][0] + 0.5 * step  # bins i, j: centres add up
        self.edges = start + step * np.arange(self.mass.size + 1)
        self.F = np.minimum(np.concatenate(([0.0], np.cumsum(self.mass))), 1.0)
        self.S = np.minimum(np.concatenate((np.cumsum(self.mass[::-1])[::-1], [0.0])), 1.0)
        self.centres = 0.5 * (self.edges[1:] + self.edges[:-1])

    def sf(self, y: ArrayLike) -> np.ndarray:
        """``P(d > y)`` (linear within a bin)."""
        return np.interp(y, self.edges, self.S, left=1.0, right=0.0)

    def tail_sf(self, y: float) -> float:
        """``P(d > y)`` beyond the grid's top: the one big jump (module docstring)."""
        track, slider = self.marginals
        median_t, median_s = (float(m.quantile(0.0)) for m in self.marginals)
        return float(min(track.sf(y - median_s) + slider.sf(y - median_t), 1.0))

    def cdf(self, y: ArrayLike) -> np.ndarray:
        """``P(d <= y)`` (linear within a bin)."""
        return np.interp(y, self.edges, self.F, left=0.0, right=1.0)

    def moments(self) -> tuple[float, float, float, float]:
        """Mean, standard deviation, skewness and kurtosis of ``d`` (the binned density)."""
        mean = float(self.mass @ self.centres)
        c = self.centres - mean
        var = float(self.mass @ c**2) + self.step**2 / 12
        mu3 = float(self.mass @ c**3)
        mu4 = float(self.mass @ c**4) + var * self.step**2 / 2
        return mean, np.sqrt(var), mu3 / var**1.5, mu4 / var**2


class Gridded(Distribution):
    """A distribution given by its cdf ``F`` and sf ``S`` at uniform ``edges`` (linear
    within a bin), with a possible atom at ``edges[0]`` (mass ``F[0]``); moments by sums
    over the bins' midpoints."""

    def __init__(
        self, edges: np.ndarray, F: np.ndarray, S: np.ndarray, offset: float = 0.0
    ) -> None:
        self.edges, self.F, self.S = edges, F, S
        self.offset = float(offset)
        self._atom = (float(edges[0]), float(F[0]))
        use_sf = S[:-1] < 0.5
        self.mass = np.maximum(np.where(use_sf, S[:-1] - S[1:], F[1:] - F[:-1]), 0.0)
        self.step = float(edges[1] - edges[0])

    def _logcdf(self, y: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(np.interp(y, self.edges, self.F, left=0.0, right=1.0))

    def _logsf(self, y: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(np.interp(y, self.edges, self.S, left=1.0, right=0.0))

    def _logpdf(self, y: np.ndarray) -> np.ndarray:
        k = np.floor((np.asarray(y, dtype=float) - self.edges[0]) / self.step).astype(int)
        inside = (k >= 0) & (k < self.mass.size)
        dens = np.where(inside, self.mass[np.clip(k, 0, self.mass.size - 1)], 0.0)
        with np.errstate(divide="ignore"):
            return np.log(dens / self.step)

    def _ppf(self, q: np.ndarray) -> np.ndarray:
        return np.interp(q, self.F, self.edges)

    def _isf(self, p: np.ndarray) -> np.ndarray:
        return np.interp(p, self.S[::-1], self.edges[::-1])

    def _central_moments(self) -> tuple[float, float, float]:
        mid = 0.5 * (self.edges[1:] + self.edges[:-1])
        y_a, p_a = self._atom
        total = p_a + self.mass.sum()
        mean = (self.mass @ mid + p_a * y_a) / total
        var = (self.mass @ (mid - mean) ** 2 + p_a * (y_a - mean) ** 2) / total
        mu3 = (self.mass @ (mid - mean) ** 3 + p_a * (y_a - mean) ** 3) / total
        return float(mean), float(var), float(mu3)


class MaxComposite(Gridded):
    """The non-Gaussian EVT: ``P(d0_tilde <= y) = F_c(y - offset)**N``.

    Parameters
    ----------
    composite : CompositeHeights
    N : float
        Number of independent points (``N_from_L(L_tilde)``).
    offset : float, optional
        Shift (Rq*); 0.5 is the paper's empirical ``+1/2``.
    """

    def __init__(self, composite: CompositeHeights, N: float, offset: float = 0.0) -> None:
        self.N, self.composite = check_N(N), composite
        with np.errstate(divide="ignore"):
            # log F from S in the upper half: F = 1 - S there has lost S's digits, and N
            # log F must keep them (N ~ 1e12 at L_tilde ~ 1e6)
            log_F = np.where(composite.S < 0.5, np.log1p(-composite.S), np.log(composite.F))
            F = np.exp(self.N * log_F)
            S = -np.expm1(self.N * log_F)
        keep = (F > 1e-300) | (np.arange(F.size) == F.size - 1)
        first = max(int(np.argmax(keep)) - 1, 0)  # one empty edge below the mass
        super().__init__(composite.edges[first:], F[first:], S[first:], offset)

    def _central_moments(self) -> tuple[float, float, float]:
        """The grid's moments and the part beyond its top (module docstring)."""
        if not hasattr(self, "_cm"):
            mean, var, mu3 = super()._central_moments()
            a1, a2, a3 = (self._beyond(k, mean) for k in (1, 2, 3))
            A2, A3 = var + a2, mu3 + a3  # moments about the grid's mean
            self._cm = (mean + a1, A2 - a1**2, A3 - 3 * a1 * A2 + 2 * a1**3)
        return self._cm

    def _beyond(self, k: int, c: float) -> float:
        """``int_Y^inf k (y - c)**(k - 1) P(M > y) dy`` past the grid's top ``Y``: 0 for
        light tails (the grid holds all but ``2 TOP`` of the maximum), ``inf`` when the
        k-th moment is."""
        shape = max(m.tail_shape for m in self.composite.marginals)
        if shape == 0.0:
            return 0.0
        if k * shape >= 1:
            return np.inf
        top = float(self.edges[-1])
        scale = max(abs(top), 1.0)

        def integrand(t: float) -> float:  # y = top + scale (e^t - 1): power tails decay in t
            y = top + scale * np.expm1(t)  # t <= T_MAX: no overflow in y**3
            exceed = -np.expm1(self.N * np.log1p(-self.composite.tail_sf(y)))
            return k * (y - c) ** (k - 1) * exceed * scale * np.exp(t)

        return quad(integrand, 0.0, T_MAX, limit=200)[0]


RESOLVE = 100
"""A maximum's distribution narrower than ``RESOLVE`` grid steps (std) is recomputed on a
finer grid (:func:`resolved`)."""


def resolved(track: Marginal, slider: Marginal, N: float) -> CompositeHeights:
    """The composite on a grid fine enough for the maximum of ``N``: the default step, or,
    where that maximum's std is below ``RESOLVE`` steps (bounded heights pinned at their
    top: Johnson SB of strong skewness, plateaus), a step of std/``RESOLVE`` on the window
    above the maximum's ``1e-12`` quantile (:class:`CompositeHeights`'s ``above``)."""
    coarse = CompositeHeights(track, slider, top=TOP / N)
    top = MaxComposite(coarse, N)
    if not top.std() < RESOLVE * coarse.step:  # resolved, or of no finite std (xi >= 1/2)
        return coarse
    step = max(top.std(), 1e-3 * coarse.step) / RESOLVE
    above = float(top.ppf(1e-12)) - 4 * coarse.step
    return CompositeHeights(track, slider, step, above=above, top=TOP / N)

"""The paper's model (:class:`Model`): Gaussian topographies of a PSD and the slider side,
built from physical or dimensionless parameters, with its grid and lattice band."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import ParameterError, real
from .domain import (
    check_alpha,
    check_b,
    check_kL_factor,
    check_L_tilde,
    check_points_per_wavelength,
    check_slider_rq,
)
from .johnson import Johnson, check_heights, heights_params
from .grid import (
    MAX_LS,
    POINTS_PER_SHORTEST_WAVELENGTH,
    TRACK_FACTOR,
    Grid,
    LatticeBand,
    grid_rule,
    smooth_ceil,
)
from .psd import PSD


@dataclass(frozen=True)
class Model:
    """A simulation case: the PSD of both surfaces, the slider side ``L`` (length) and the
    grid's points per shortest wavelength ``points_per_wavelength`` (``dx_max = 1/(P ks)``).

    A slider unlike its track (``docs/curved.md``) has its own ``slider_psd`` (same ``kL``
    and ``ks``: the grid resolves both), or none and ``smooth_slider`` (all heights zero);
    then the composite spectrum, the sum of the two PSDs, gives ``rq_star``, ``lambda0``,
    ``delta_z`` and ``N``, as for measured surfaces. Default: the track's PSD, today's case.

    The heights' distribution: Gaussian (``marginal`` None), or Johnson's translation of the
    Gaussian field, each body's own seen from outside it (:func:`~clrough.model.johnson.
    check_heights`; ``docs/nongaussian.md``).
    """

    psd: PSD
    L: float
    track_factor: int = TRACK_FACTOR
    points_per_wavelength: int = POINTS_PER_SHORTEST_WAVELENGTH
    slider_psd: PSD | None = None
    smooth_slider: bool = False
    slider_stats: tuple[float, float, float] | None = None  # (alpha, b, rq) as given
    marginal: Johnson | None = None

    size_name = "L_tilde"

    @classmethod
    def from_physical(
        cls,
        S0: float,
        kl: float,
        ks: float,
        alpha: float,
        L: float,
        kL: float | None = None,
        track_factor: int = TRACK_FACTOR,
        points_per_wavelength: int = POINTS_PER_SHORTEST_WAVELENGTH,
        skewness: float = 0.0,
        kurtosis: float = 3.0,
    ) -> Model:
        """Build from S0 (length**4), kl, ks (cycles/length), alpha and L (length).

        ``kL`` defaults to ``1/L``. ``skewness``, ``kurtosis``: of the heights (default the
        Gaussian's, 0 and 3; see :func:`~clrough.model.johnson.check_heights`).
        """
        real(L, "L", "a finite number > 0", lambda v: v > 0)
        marginal = check_heights(skewness, kurtosis)
        psd = PSD(S0=S0, kL=1.0 / L if kL is None else kL, kl=kl, ks=ks, alpha=alpha)
        return cls(
            psd=psd,
            L=L,
            track_factor=track_factor,
            points_per_wavelength=check_points_per_wavelength(points_per_wavelength),
            marginal=marginal,
        )

    @classmethod
    def from_dimensionless(
        cls,
        alpha: float,
        b: float,
        L_tilde: float,
        kL_factor: float = 1.0,
        track_factor: int = TRACK_FACTOR,
        points_per_wavelength: int = POINTS_PER_SHORTEST_WAVELENGTH,
        slider_alpha: float | None = None,
        slider_b: float | None = None,
        slider_rq: float | None = None,
        skewness: float = 0.0,
        kurtosis: float = 3.0,
    ) -> Model:
        """Build in the units Rq = 1, lambda0 = 1 (the track's) from alpha, b = kl/ks and
        L_tilde = L/lambda0.

        ``kL = kL_factor / L``. ``ks`` is solved so that lambda0 = 1, then S0 so that Rq = 1.
        ``points_per_wavelength`` (P, an integer in [4, 64]) sets ``dx_max = 1/(P ks)``.
        ``slider_alpha``, ``slider_b`` (its ``kl/ks``, the same ``ks``) and ``slider_rq``
        (its rms over the track's, >= 0; 0: a smooth slider) default to the track's; any of
        them given and different makes a slider unlike its track (see :class:`Model`).
        ``skewness``, ``kurtosis``: of both surfaces' heights (default the Gaussian's, 0 and 3;
        see :func:`~clrough.model.johnson.check_heights`).
        """
        alpha, b = check_alpha(alpha), check_b(b)
        marginal = check_heights(skewness, kurtosis)
        points = check_points_per_wavelength(points_per_wavelength)
        L_tilde, kL_factor = check_L_tilde(L_tilde), check_kL_factor(kL_factor)
        kL = kL_factor / L_tilde

        def lambda0_minus_one(ks: float) -> float:
            return PSD(1.0, kL, b * ks, ks, alpha).lambda0 - 1.0

        # kL < kl needs L_tilde above a threshold proportional to kL_factor (closed form,
        # scale-free): checked first, so that no PSD of an absurd scale is ever evaluated
        needed = _smallest_L_tilde(alpha, b, kL_factor)
        ks_min = max(kL / b * (1 + 1e-12), 1e-6)
        if kL > 0 and (L_tilde < needed * (1 - 1e-6) or lambda0_minus_one(ks_min) <= 0):
            if kL_factor != 1:
                raise ParameterError(
                    "kL_factor",
                    f"< {L_tilde / _smallest_L_tilde(alpha, b, 1.0):.4g} for "
                    f"alpha={alpha:.12g}, b={b:.12g}, L_tilde={L_tilde:.12g} so that kL < kl",
                    kL_factor,
                )
            raise ParameterError(
                "L_tilde",
                f"> {needed:.4g} for alpha={alpha:.12g}, b={b:.12g} so that kL < kl",
                L_tilde,
            )
        # lambda0 scales as 1/ks without the cut at kL, which only lowers it: the root lies
        # below the uncut PSD's; the usual bracket's end (1e6) holds it but for very steep,
        # narrow PSDs (alpha = 20, b = 1e-12: ks ~ 7e11)
        hi = 1e6
        if not (ks_min < hi and lambda0_minus_one(hi) < 0):
            hi = 2 * PSD(1.0, 0.0, b, 1.0, alpha).lambda0  # lambda0 = 1/2 there, uncut
        ks = brentq(lambda0_minus_one, ks_min, hi, xtol=1e-15, rtol=1e-15)
        unit = PSD(1.0, kL, b * ks, ks, alpha)
        psd = PSD(1.0 / unit.M0, kL, b * ks, ks, alpha)
        return cls(
            psd=psd,
            L=float(L_tilde),
            track_factor=track_factor,
            points_per_wavelength=points,
            marginal=marginal,
            **_slider(psd, alpha, b, slider_alpha, slider_b, slider_rq),
        )

    @property
    def like_track(self) -> bool:
        """Whether the slider is another draw of the track's PSD (the paper's case)."""
        return self.slider_stats is None

    def surface_psd(self, surface: int) -> PSD:
        """The PSD of ``surface`` (0 the slider, 1 the track; see ``clrough.surface``)."""
        return self.slider_psd if surface == 0 and self.slider_psd is not None else self.psd

    def _moment(self, i: int) -> float:
        """The composite spectrum's moment ``M_i``: the track's plus the slider's."""
        return self.psd.moment(i) + (0.0 if self.slider_psd is None else self.slider_psd.moment(i))

    @property
    def rq_star(self) -> float:
        """The unit of d0, height units: ``sqrt(2) Rq`` for a slider like its track, else
        the composite spectrum's rms ``sqrt(M0_track + M0_slider)``."""
        if self.like_track:
            return float(np.sqrt(2.0) * self.Rq)
        return float(np.sqrt(self._moment(0)))

    @property
    def L_tilde(self) -> float:
        """Slider side in units of lambda0."""
        return self.L / self.psd.lambda0

    @property
    def N(self) -> float:
        """The paper's number of independent patches, ``(4/pi) (L/lambda0)**2`` (lambda0 of
        the composite spectrum for a slider unlike its track; else ``(4/pi) L_tilde**2``)."""
        if self.like_track:
            return 4 / np.pi * self.L_tilde**2
        return 4 / np.pi * (self.L / self.lambda0) ** 2

    @property
    def Rq(self) -> float:
        """rms height of the PSD, height units."""
        return self.psd.Rq

    @property
    def lambda0(self) -> float:
        """Central wavelength of the PSD (of the composite spectrum for a slider unlike its
        track: ``sqrt(M0/M2)/2``), length units."""
        if self.like_track:
            return self.psd.lambda0
        return float(np.sqrt(self._moment(0) / self._moment(2)) / 2)

    @property
    def delta_z(self) -> float:
        """Spectral bandwidth of the PSD (of the composite spectrum for a slider unlike its
        track), in [0, 1]."""
        if self.like_track:
            return float(self.psd.delta_z)
        m0, m1, m2 = (self._moment(i) for i in range(3))
        return float(np.sqrt(max(0.0, 1 - m1**2 / (m0 * m2))))

    @property
    def L_over_dx_max(self) -> float:
        """``L / dx_max`` with ``dx_max = 1/(P ks)``: points per side before rounding (a float;
        the paper's count at the default ``P = 12``)."""
        return self.L * self.points_per_wavelength * self.psd.ks

    @property
    def grid(self) -> Grid:
        """The grid: ``Ls`` the smallest smooth count ``>= L/dx_max`` and ``dx = L/Ls``.

        ``dx <= 1/(P ks)`` (at least P points per shortest wavelength) and the slider is
        exactly ``L`` wide, so its fundamental modes ``|k| = 1/L`` lie on the lattice at
        ``kL`` (default ``1/L``); every FFT length (``Ls``, ``track_factor * Ls``) has prime
        factors ``<= FFT_SMOOTH_BOUND`` when ``track_factor`` has.
        """
        points = self.L_over_dx_max
        if not points <= MAX_LS:
            raise ParameterError(
                "L_tilde",
                f"small enough for at most {MAX_LS} points per side (L/dx = {points:.4g})",
                float(f"{self.L_tilde:.12g}"),
            )
        # a hair of tolerance: L/dx_max = 500.0000000001 from rounding still needs 500 points
        Ls = smooth_ceil(math.ceil(points * (1 - 1e-12)))
        return Grid(Ls=Ls, dx=self.L / Ls, track_factor=self.track_factor)

    def params(self, draws: int, seed: int) -> dict:
        """The ``params`` of ``summary.json``: the case, seed and draws, and the PSD; and
        ``points_per_wavelength`` only when it is not the paper's 12, ``skewness`` and
        ``kurtosis`` only when the heights are not Gaussian (a default run's parameters are
        those of every run before these options)."""
        psd = self.psd
        points = self.points_per_wavelength
        return {
            "model": "psd",
            "alpha": psd.alpha,
            "b": psd.b,
            "L_tilde": self.L_tilde,
            "track_factor": self.track_factor,
            "seed": seed,
            "draws": draws,
            "kL": psd.kL,
            "S0": psd.S0,
            "kl": psd.kl,
            "ks": psd.ks,
            "L": self.L,
            "Rq": psd.Rq,
            "lambda0": psd.lambda0,
            **(
                {}
                if points == POINTS_PER_SHORTEST_WAVELENGTH
                else {"points_per_wavelength": points}
            ),
            **(
                {}
                if self.like_track
                else dict(zip(("slider_alpha", "slider_b", "slider_rq"), self.slider_stats or ()))
            ),
            **heights_params(self.marginal),
        }

    def grid_record(self) -> dict:
        """The grid as recorded in ``summary.json``: sizes, steps and the rule that made them."""
        grid, lambda0 = self.grid, self.psd.lambda0
        return {
            "slider_shape": list(grid.slider_shape),
            "track_shape": list(grid.track_shape),
            "positions": grid.positions,
            "dx": grid.dx,
            "dU": grid.dx / lambda0,
            "L": grid.L,
            "dx_max": 1 / (self.points_per_wavelength * self.psd.ks),
            "L_over_dx_max": self.L_over_dx_max,
            "ks_tilde": self.psd.ks * lambda0,
            "rule": grid_rule(self.points_per_wavelength),
        }

    def band(self, shape: tuple[int, int]) -> LatticeBand:
        """The :class:`LatticeBand` of this model's PSD on a surface of ``shape`` (its grid)."""
        return LatticeBand.of(self.psd, shape, self.grid.dx)


def _slider(
    psd: PSD,
    alpha: float,
    b: float,
    slider_alpha: float | None,
    slider_b: float | None,
    slider_rq: float | None,
) -> dict:
    """The slider's fields of a :class:`Model` of track ``psd`` (``alpha``, ``b``): none when
    the given statistics are the track's."""
    s_alpha = alpha if slider_alpha is None else check_alpha(slider_alpha, "slider_alpha")
    s_b = b if slider_b is None else check_b(slider_b, "slider_b")
    rq = 1.0 if slider_rq is None else check_slider_rq(slider_rq, "slider_rq")
    if (s_alpha, s_b, rq) == (alpha, b, 1.0):
        return {}
    stats = {"slider_stats": (s_alpha, s_b, rq)}
    if rq == 0:
        return {**stats, "smooth_slider": True}
    if not s_b * psd.ks > psd.kL:
        raise ParameterError(
            "slider_b",
            f"> {psd.kL / psd.ks:.4g} (kL/ks: the slider's PSD needs its plateau, kL < kl)",
            s_b,
        )
    shape = PSD(1.0, psd.kL, s_b * psd.ks, psd.ks, s_alpha)
    return {
        **stats,
        "slider_psd": PSD(rq**2 * psd.M0 / shape.M0, psd.kL, s_b * psd.ks, psd.ks, s_alpha),
    }


def _smallest_L_tilde(alpha: float, b: float, kL_factor: float) -> float:
    """The L_tilde at which kL reaches kl (the plateau vanishes), for the error message."""
    # With kl -> kL the PSD is a pure power law on [kL, kL/b], so lambda0 * kL is fixed.
    kl = 1.0 + 1e-9
    with np.errstate(over="ignore"):  # a huge kL_factor: inf, refused
        return kL_factor / PSD(1.0, 1.0, kl, kl / b, alpha).lambda0

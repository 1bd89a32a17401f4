"""The dimensionless case's domain: the checks of ``alpha``, ``b``, ``L_tilde``, ``kL_factor``
and ``points_per_wavelength`` that :meth:`~clrough.model.Model.from_dimensionless` and a
campaign's loader apply."""

from __future__ import annotations

from ..errors import real

# The dimensionless case's domain (the paper: 3 <= alpha <= 4, 0.05 <= b <= 1). Within it the
# PSD's closed forms stay finite in float64 for any slider (b**(2 - alpha) <= 1e216) and
# lambda0 = 1 is solved by a bracketed root; a case of a bigger grid than MAX_LS is refused.
ALPHA_MAX = 20.0  # Hurst exponent alpha/2 - 1 <= 9
B_MIN = 1e-12  # twelve decades of self-affine band
# Points per shortest wavelength P (dx_max = 1/(P ks)), an integer: P >= 4 keeps ks at most
# half the Nyquist wavenumber 1/(2 dx) (P = 2 puts ks on it, where the kernel zeroes the
# self-conjugate modes), and P <= 64 bounds the grid at 5.3x the paper's points per side.
POINTS_PER_WAVELENGTH_RANGE = (4, 64)


def check_alpha(alpha: object, name: str = "alpha") -> float:
    """The PSD slope as a float, or a ParameterError naming ``name``: finite, in (2, ALPHA_MAX]."""
    return real(alpha, name, f"a number in (2, {ALPHA_MAX:g}]", lambda a: 2 < a <= ALPHA_MAX)


def check_b(b: object, name: str = "b") -> float:
    """``kl/ks`` as a float, or a ParameterError naming ``name``: finite, in [B_MIN, 1]."""
    return real(b, name, f"a number in [{B_MIN:g}, 1]", lambda v: B_MIN <= v <= 1)


def check_L_tilde(L_tilde: object, name: str = "L_tilde") -> float:
    """``L/lambda0`` as a float, or a ParameterError naming ``name``: finite, > 0 (the grid
    then refuses a slider of more than MAX_LS points per side)."""
    return real(L_tilde, name, "a finite number > 0", lambda v: v > 0)


def check_kL_factor(kL_factor: object, name: str = "kL_factor") -> float:
    """``kL L`` as a float, or a ParameterError naming ``name``: finite, >= 0."""
    return real(kL_factor, name, "a finite number >= 0", lambda v: v >= 0)


def check_points_per_wavelength(points: object, name: str = "points_per_wavelength") -> int:
    """Points per shortest wavelength ``P`` (``dx_max = 1/(P ks)``) as an int, or a
    ParameterError naming ``name``: an integer (an integral float too) in
    :data:`POINTS_PER_WAVELENGTH_RANGE`, not a bool, not inf or nan."""
    lo, hi = POINTS_PER_WAVELENGTH_RANGE
    allowed = f"an integer in [{lo}, {hi}] (points per shortest wavelength)"
    return int(real(points, name, allowed, lambda v: lo <= v <= hi and v == int(v)))


def check_R_tilde(R_tilde: object, name: str = "R_tilde") -> float:
    """A curved slider's ``R_tilde = R Rq*/lambda0**2`` as a float, or a ParameterError
    naming ``name``: finite, > 0."""
    return real(R_tilde, name, "a finite number > 0 (R_tilde = R Rq*/lambda0**2)", lambda v: v > 0)


def check_slider_rq(rq: object, name: str = "slider_rq") -> float:
    """The slider's rms over the track's as a float, or a ParameterError naming ``name``:
    finite, >= 0 (0: a smooth slider)."""
    return real(
        rq, name, "a finite number >= 0 (rms of the slider over the track's)", lambda v: v >= 0
    )

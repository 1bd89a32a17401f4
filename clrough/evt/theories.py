"""Every theory's mean, standard deviation and skewness of ``d0_tilde`` for one case: the
Gaussian ones (:func:`predictions`) and the non-Gaussian ones (:func:`nongaussian_predictions`)."""

from __future__ import annotations

import logging

import numpy as np

from ..errors import ParameterError, real
from .composite import MaxComposite, resolved
from .curved import CurvedEulerCharacteristic, CurvedMaxGaussian
from .euler import LAMBDA2_TILDE, EulerCharacteristic
from .form import SliderForm
from .gumbel import GUMBEL_SKEWNESS, gumbel_limit
from .heights import Marginal, Translated
from .maxgauss import MaxGaussian, N_from_L
from .semiempirical import preumont
from .translated import TranslatedEC, ec_summary

log = logging.getLogger(__name__)

PINNED_BINS = 10
"""A maximum whose std spans fewer bins of its grid is pinned at the composite's top (heights
at the edge of Johnson's family, nearly two-valued): its std and skewness are not resolved."""
NG_N_MAX = 1e10
"""The non-Gaussian theories' largest N (the composite's tail, ``P >~ 1e-14``, holds the
maximum of up to ~1e10 points)."""

L_TILDE_MAX = 1e150  # N = (4/pi) L_tilde**2 stays a float64


def predictions(
    N: float | None = None,
    delta: float | None = None,
    L_tilde: float | None = None,
    form: str = "flat",
    R_tilde: float | None = None,
) -> dict[str, dict[str, float]]:
    """Mean, standard deviation and skewness of ``d0_tilde`` from every theory.

    Parameters
    ----------
    N : float, optional
        Number of independent points; default ``N_from_L(L_tilde)``.
    delta : float, optional
        Spectral bandwidth (``delta_z``); adds ``"Preumont"``.
    L_tilde : float, optional
        Slider side over ``lambda0``; adds ``"Euler characteristic"`` and ``"EC (1 - E chi)"``.
    form : str, optional
        The slider's form (:data:`clrough.evt.form.FORMS`); with a curved one (and
        ``L_tilde`` and ``R_tilde`` given) adds the curved predictions
        (:mod:`clrough.evt.curved`): ``"EVT curved"``, ``"EVT+1/2 curved"``,
        ``"EVT curved + EC shift"``, ``"EC curved"`` (:func:`curved_predictions`).
        The flat ones stay, for comparison: they are the ``R_tilde -> oo`` limit.
    R_tilde : float, optional
        The form's radius ``R Rq*/lambda0**2``.

    Returns
    -------
    dict
        ``{name: {"mean", "std", "skew"}}`` for ``"EVT"``, ``"EVT+1/2"``, ``"Gumbel"``,
        ``"Preumont"`` (skewness: Gumbel's), ``"Euler characteristic"`` (Poisson variant) and
        ``"EC (1 - E chi)"`` (the clipped variant); units of Rq*.
    """
    if L_tilde is not None:  # N = (4/pi) L_tilde**2 > 1 (the Gumbel limit) and finite
        real(
            L_tilde,
            "L_tilde",
            f"a number in ({np.sqrt(np.pi / 4):.4g}, {L_TILDE_MAX:g}] (N = (4/pi) L_tilde**2 > 1)",
            lambda L: np.sqrt(np.pi / 4) < L <= L_TILDE_MAX,
        )
    if N is None:
        if L_tilde is None:
            raise ParameterError("N", "given, or L_tilde given")
        N = float(N_from_L(L_tilde))
    out = {"EVT": MaxGaussian(N).summary(), "EVT+1/2": MaxGaussian(N, 0.5).summary()}
    g = gumbel_limit(N)
    out["Gumbel"] = {"mean": float(g.mean()), "std": float(g.std()), "skew": GUMBEL_SKEWNESS}
    if delta is not None:
        mean, std = preumont(N, delta)
        out["Preumont"] = {"mean": mean, "std": std, "skew": GUMBEL_SKEWNESS}
    if L_tilde is not None:
        out["Euler characteristic"] = EulerCharacteristic(L_tilde).summary()
        out["EC (1 - E chi)"] = EulerCharacteristic(L_tilde, variant="ec").summary()
    if form == "flat" and R_tilde is not None:
        raise ParameterError("R_tilde", "given only with a curved slider form", R_tilde)
    if form != "flat":
        out.update(curved_predictions(SliderForm.of(form, _given(L_tilde, "L_tilde"), R_tilde)))
    return out


def _given(value: float | None, name: str) -> float:
    if value is None:
        raise ParameterError(name, "given with a curved slider form")
    return value


def curved_predictions(form: SliderForm) -> dict[str, dict[str, float]]:
    """Mean, standard deviation and skewness (Rq*) of ``d0_tilde`` for a curved slider:
    ``"EVT curved"``, ``"EVT+1/2 curved"`` (:class:`CurvedMaxGaussian`), ``"EC curved"``
    (:class:`CurvedEulerCharacteristic`, its default variant) and ``"EVT curved + EC shift"``:
    the curved EVT shifted by the flat slider's continuous-field correction, the flat EC's
    mean less the flat EVT's on the same square (``ec_shift``; a heuristic, docs/curved.md)."""
    evt = CurvedMaxGaussian(form).summary()
    return {
        "EVT curved": evt,
        "EVT+1/2 curved": {**evt, "mean": evt["mean"] + 0.5},
        "EVT curved + EC shift": {**evt, "mean": evt["mean"] + ec_shift(form.L)},
        "EC curved": CurvedEulerCharacteristic(form).summary(),
    }


def ec_shift(L_tilde: float) -> float:
    """``<d0>`` of the flat EC less the flat EVT's (Rq*) for a square of side ``L_tilde``:
    what the continuous field adds to ``N`` independent points (0.61 at ``L_tilde = 16``)."""
    return float(EulerCharacteristic(L_tilde).mean() - MaxGaussian(N_from_L(L_tilde)).mean())


def nongaussian_predictions(
    track: Marginal,
    slider: Marginal,
    N: float,
    L_tilde: float | None = None,
    lambda2: float = LAMBDA2_TILDE,
    rq_star: float = 1.0,
) -> dict[str, dict[str, float]]:
    """Mean, standard deviation and skewness of ``d0_tilde`` from the non-Gaussian theories.

    Parameters
    ----------
    track, slider : Marginal
        The bodies' outward heights, units of d0's unit (:mod:`clrough.evt.heights`).
    N : float
        Number of independent points.
    L_tilde : float, optional
        Slider side over ``lambda0``; with two :class:`Translated` marginals adds ``"NG EC"``.
    lambda2 : float, optional
        The underlying Gaussian fields' gradient variance per ``lambda0**-2``
        (:class:`TranslatedEC`).
    rq_star : float, optional
        Rq* in d0's unit (1 unless d0's unit is another, a given ``rq_star`` of ``scan``):
        the paper's +1/2 is ``0.5 Rq*``.

    Returns
    -------
    dict
        ``{name: {"mean", "std", "skew"}}`` for ``"NG EVT"`` (:class:`MaxComposite`),
        ``"NG EVT+1/2"`` (the same shifted by 0.5 Rq*) and ``"NG EC"``
        (:class:`TranslatedEC`), each on a grid that resolves it (``resolved``,
        ``resolved_ec``).
    """
    if not N <= NG_N_MAX:
        raise ParameterError(
            "N",
            f"at most {NG_N_MAX:.0e} for the non-Gaussian theories (the composite's FFT "
            "round-off limits its tail to P >~ 1e-14)",
            N,
        )
    composite = resolved(track, slider, N)
    evt = _spread_resolved(MaxComposite(composite, N))
    out = {"NG EVT": evt, "NG EVT+1/2": {**evt, "mean": evt["mean"] + 0.5 * rq_star}}
    if L_tilde is not None and isinstance(track, Translated) and isinstance(slider, Translated):
        out["NG EC"] = ec_summary(lambda: TranslatedEC(track, slider, L_tilde, lambda2, composite))
    return out


def _spread_resolved(top: MaxComposite) -> dict[str, float]:
    """``top``'s summary; its std and skewness NaN, with a warning, where the grid does not
    resolve them (:data:`PINNED_BINS`): the mean, the top it is pinned at, stays."""
    out = top.summary()
    if out["std"] < PINNED_BINS * top.composite.step:
        log.warning(
            "the non-Gaussian EVT's maximum is pinned within %d grid steps (%.2g) of the "
            "composite's top: its std and skewness are below the grid's resolution",
            PINNED_BINS,
            top.composite.step,
        )
        out["std"] = out["skew"] = float("nan")
    return out

"""The theories for given (measured) surfaces from their measured scales, and the spread of
the predictions over the estimators of those scales (``clrough scan``'s ``measured`` record,
docs/measured.md): the systematic error the choice of estimator leaves."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .euler import EulerCharacteristic
from .theories import predictions

EC_ROWS = (("Euler characteristic", "poisson"), ("EC (1 - E chi)", "ec"))


def scale_predictions(
    scales: dict, form: str = "flat", R_tilde: float | None = None
) -> dict[str, dict[str, float]]:
    """Every theory's (mean, std, skew) of ``d0 / Rq*`` for one estimator's ``scales``
    (``N``, ``delta_z``, ``L_tilde``, ``Rq_star``, the slider's sides ``Lx``, ``Ly`` and the
    composite's ``gradient_covariance``, unit**2/length**2): :func:`predictions`, with the
    Euler characteristic of the ``Lx`` x ``Ly`` rectangle from the measured 2-D gradient
    covariance over ``Rq*``**2 (:meth:`EulerCharacteristic.rectangle`: ``sqrt(det)``, not
    the isotropic ``trace/2``). ``form``, ``R_tilde``: a curved slider's, whose predictions
    (:func:`predictions`) are added."""
    out = predictions(
        N=scales["N"],
        delta=scales["delta_z"],
        L_tilde=scales["L_tilde"],
        form=form,
        R_tilde=R_tilde,
    )
    lam = np.asarray(scales["gradient_covariance"], dtype=float) / scales["Rq_star"] ** 2
    for name, variant in EC_ROWS:
        out[name] = EulerCharacteristic.rectangle(
            scales["Lx"], scales["Ly"], lam, variant
        ).summary()
    return out


def rescaled(predictions: dict[str, dict[str, float]], factor: float) -> dict:
    """``predictions`` with their means and stds times ``factor`` (another height unit; the
    skewness has none)."""
    return {
        theory: {k: v * (factor if k != "skew" else 1.0) for k, v in row.items()}
        for theory, row in predictions.items()
    }


def scale_systematic(
    measured: dict, heights: Callable[[dict], dict[str, dict[str, float]]] | None = None
) -> dict:
    """The predictions of each estimator of ``measured.scales`` (the estimator's own, at the
    record's top level, and each alternative's), in d0's unit (``measured["d0_unit"]``: the
    estimator's Rq*, or a given one; each estimator's mean and std times its ``Rq_star`` over
    it; the skewness has no unit), and for each theory and moment their range ``low``,
    ``high`` and the largest deviation of an alternative from the estimator's
    (``systematic``).

    ``heights``: the theories of the measured height distributions (the non-Gaussian ones)
    at one estimator's scales (its ``N``, the slider's sides and gradient covariance), added
    to each row as they are: those heights are in d0's unit whatever the scales.
    """
    record = measured["scales"]
    unit = measured.get("d0_unit", measured["Rq_star"])
    extra = heights or (lambda scales: {})
    estimators = {record["estimator"]: measured, **record["alternatives"]}
    rows = {
        name: {
            **rescaled(scale_predictions(scales), scales["Rq_star"] / unit),
            **extra(scales),
        }
        for name, scales in estimators.items()
    }
    primary = rows[record["estimator"]]
    spread = {
        theory: {
            k: {
                "low": min(r[theory][k] for r in rows.values()),
                "high": max(r[theory][k] for r in rows.values()),
                "systematic": max(abs(r[theory][k] - v) for r in rows.values()),
            }
            for k, v in row.items()
        }
        for theory, row in primary.items()
    }
    return {"estimator": record["estimator"], "predictions": rows, "spread": spread}

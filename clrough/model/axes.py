"""A case's axes beyond ``(alpha, b, L_tilde)``: what a campaign may sweep besides them, one
registration each (:func:`register_axis`).

An axis is a task field and a campaign grid key (``name``), the check of its domain, the
``params`` key of ``summary.json`` that records it, and what it sets: a keyword of
:meth:`~clrough.model.Model.from_dimensionless` (``target = "model"``, the keyword being
``param``), or the radius of the slider's form (``target = "form"``). A task holds an axis
only where its campaign gives it, so the tasks, store keys and seeds of a campaign without
these axes are those they always were. Another model option is one more line::

    register_axis(CaseAxis("skewness", check_skewness, "skewness"))
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from .domain import check_alpha, check_b, check_R_tilde, check_slider_rq
from .johnson import check_kurtosis, check_skewness


@dataclass(frozen=True)
class CaseAxis:
    """One axis of a case beyond ``(alpha, b, L_tilde)`` (see the module docstring)."""

    name: str
    check: Callable[[object, str], float]
    param: str
    target: str = "model"  # "model": Model.from_dimensionless(param=...); "form": R_tilde
    default: float | None = None  # a case's value where it records none (None: no value)


CASE_AXES: dict[str, CaseAxis] = {}


def register_axis(axis: CaseAxis) -> CaseAxis:
    """Add ``axis`` to :data:`CASE_AXES` (its order is the order of a case's extra values)."""
    if axis.name in CASE_AXES or axis.target not in ("model", "form"):
        raise ValueError(f"case axis {axis.name!r}: registered already, or an unknown target")
    CASE_AXES[axis.name] = axis
    return axis


register_axis(CaseAxis("R_tilde", check_R_tilde, "slider_radius", "form"))
register_axis(CaseAxis("slider_alpha", check_alpha, "slider_alpha"))
register_axis(CaseAxis("slider_b", check_b, "slider_b"))
register_axis(CaseAxis("slider_rq", check_slider_rq, "slider_rq", default=1.0))
# non-Gaussian heights (docs/nongaussian.md): a pair outside Johnson's family is skipped
register_axis(CaseAxis("skewness", check_skewness, "skewness", default=0.0))
register_axis(CaseAxis("kurtosis", check_kurtosis, "kurtosis", default=3.0))


def model_options(values: dict) -> dict:
    """The keywords of :meth:`~clrough.model.Model.from_dimensionless` among ``values`` (a
    task, or a case's extra axes by name)."""
    return {
        axis.param: values[name]
        for name, axis in CASE_AXES.items()
        if axis.target == "model" and name in values
    }


def extra_values(values: dict) -> dict:
    """The registered axes among ``values`` (a task), by name, in registration order."""
    return {name: values[name] for name in CASE_AXES if name in values}

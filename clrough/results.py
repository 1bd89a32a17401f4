"""Cases of run folders and stores, their analysis against the theories: ``analysis.json``
of a case, ``summary.csv`` of a store."""

from __future__ import annotations

import csv
import io
import logging
from pathlib import Path
from typing import Any

import numpy as np

from .analysis import analyze, analyze_tilt, grid_bias
from .case import Case
from .errors import ParameterError
from .evt import (
    FORMS,
    EmpiricalHeights,
    Marginal,
    OrderStatistic,
    Translated,
    TranslatedEC,
    format_table,
    gaussian,
    johnson,
    nongaussian_predictions,
    predictions,
    rescaled,
    scale_predictions,
    scale_systematic,
    tilt_prediction,
)
from .evt.translated import ec_summary
from .io import add_to_folder, check_output_path, output_lock, save_json, write_bytes
from .model import CASE_AXES, check_heights
from .store import SUMMARY, Store, cases
from .summary import MOMENTS
from .target import draw_means, standard_error

log = logging.getLogger(__name__)


ANALYSIS = "analysis.json"  # a run folder's analysis


def load_cases(path: str | Path) -> list[Case]:
    """The cases of a campaign store (files it cannot use reported as warnings of this
    module's logger), or the one case of a run folder."""
    path = Path(path)
    if (path / "draws").is_dir():
        found, rejected = cases(path)
        for reason in rejected:
            log.warning("%s; left out", reason)
        return found
    return [Case.read(path)]


def store_case(path: str | Path, key: tuple | None = None) -> Case:
    """The case ``key = (alpha, b, L_tilde, *(name, value) pairs of its extras)`` of the store
    at ``path`` (needless if it holds only one; the pairs, if its cases differ in them).

    A case matches where each pair is its value (an axis it does not record: the axis'
    default, Gaussian heights' skewness 0 and kurtosis 3); of several, the one whose every
    recorded extra that the matches differ in is named: ``ALPHA,B,L`` alone is the case of
    no extra axes, as its label says."""
    found = load_cases(path)
    listed = "; ".join(c.label for c in sorted(found, key=_key))
    if key is None:
        if len(found) != 1:
            raise ParameterError(
                "key", f"given, ALPHA,B,L: the store holds {len(found)} cases ({listed})"
            )
        return found[0]
    hits = [
        c
        for c in found
        if np.allclose(c.key, key[:3], rtol=1e-9, atol=0)
        and all(_same(_extra(c, name), value) for name, value in key[3:])
    ]
    if len(hits) > 1:
        named = {name for name, _ in key[3:]}
        differ = {
            n for c in hits for n in c.extras if len({str(h.extras.get(n)) for h in hits}) > 1
        }
        hits = [c for c in hits if not (set(c.extras) & differ) - named]
    if len(hits) != 1:
        given = ",".join([*(f"{v:g}" for v in key[:3]), *(f"{k}={v}" for k, v in key[3:])])
        raise ParameterError("key", f"one of the store's cases: {listed}", given)
    return hits[0]


def _extra(case: Case, name: str) -> object:
    """The case's value of extra ``name``: recorded, or the axis' default."""
    axis = CASE_AXES.get(name)
    return case.extras.get(name, None if axis is None else axis.default)


def _same(value: object, wanted: object) -> bool:
    """Whether a case's extra ``value`` is the ``wanted`` one (numbers to 1e-9)."""
    if isinstance(value, float) and isinstance(wanted, float):
        return bool(np.isclose(value, wanted, rtol=1e-9, atol=0))
    return value == wanted


def _key(case: Case) -> tuple:
    return (case.key, case.label)


def theory(case: Case) -> dict[str, dict[str, float]]:
    """Every theory's (mean, std, skew) for the case's N, delta_z and L_tilde: for a curved
    slider of a parabolic form also the curved ones (:func:`slider_form`); given surfaces with
    measured scales: :func:`clrough.evt.scale_predictions` (the Euler characteristic from
    their 2-D gradient covariance); non-Gaussian heights: the non-Gaussian theories beside
    them (:func:`nongaussian_theory`)."""
    form, R_tilde = slider_form(case)
    if _has_scales(case):
        out = scale_predictions(case.summary["measured"], form=form, R_tilde=R_tilde)
    else:
        L_tilde = case.theory_L_tilde
        if L_tilde is not None and "slider" in case.summary:
            L_tilde = float(np.sqrt(np.pi * case.N / 4.0))  # the composite spectrum's
        out = predictions(N=case.N, delta=case.delta_z, L_tilde=L_tilde, form=form, R_tilde=R_tilde)
    return {**rescaled(out, rq_star_in_d0_unit(case)), **nongaussian_theory(case)}


def rq_star_in_d0_unit(case: Case) -> float:
    """Rq* (the Gaussian theories' unit) in d0's: ``Rq*/d0_unit`` for given surfaces scanned
    with a given ``rq_star``, else 1 (a summary without ``d0_unit``: d0 is in Rq*)."""
    measured = case.summary["measured"] if case.is_measured else {}
    if "d0_unit" not in measured:
        return 1.0
    return measured["Rq_star"] / measured["d0_unit"]


def slider_form(case: Case) -> tuple[str, float | None]:
    """The slider's form name as the theories know it (a table: ``flat``, no prediction knows
    its form) and its ``R_tilde`` (None when flat; given surfaces record R in their unit and
    ``R_tilde`` from their Rq* and lambda0 in ``measured``)."""
    form = case.params.get("slider_form", "flat")
    if form not in FORMS:
        return "flat", None
    R_tilde = (
        case.summary["measured"].get("R_tilde")
        if case.is_measured
        else case.params.get("slider_radius")
    )
    return form, None if form == "flat" else R_tilde


def nongaussian_theory(case: Case, scales: dict | None = None) -> dict[str, dict[str, float]]:
    """The non-Gaussian theories of the case's heights (:func:`height_marginals`; none for
    Gaussian ones): :func:`clrough.evt.nongaussian_predictions`, and for measured heights the
    EC of their Johnson models (:func:`johnson_ec`) as ``"NG EC (Johnson fit)"``.

    ``scales``: given surfaces' scales of one estimator (``N``, ``L_tilde``, the slider's
    sides and the composite's gradient covariance; default the case's own), for
    :func:`clrough.evt.scale_systematic`.
    """
    marginals = height_marginals(case)
    if marginals is None:
        return {}
    if not case.is_measured:
        return nongaussian_predictions(*marginals, N=case.N, L_tilde=case.theory_L_tilde)
    measured = case.summary["measured"]
    scales = measured if scales is None else scales
    out = nongaussian_predictions(*marginals, N=scales["N"], rq_star=rq_star_in_d0_unit(case))
    ec = johnson_ec(marginals, scales, measured["d0_unit"])  # type: ignore[arg-type]
    if ec is not None:
        out["NG EC (Johnson fit)"] = ec
    return out


def johnson_ec(
    marginals: tuple[EmpiricalHeights, EmpiricalHeights], scales: dict, unit: float
) -> dict[str, float] | None:
    """The EC prediction (:func:`clrough.evt.translated.ec_summary`) of measured heights as
    translated fields (:func:`johnson_models`) on the slider's ``Lx`` x ``Ly`` rectangle
    (:meth:`TranslatedEC.rectangle`), the Gaussian fields' gradient covariance the measured
    composite's (``scales``' ``gradient_covariance``, height unit**2/length**2) over
    ``unit**2`` (the heights', d0's unit) and over the translations' gradient factor; None
    where :func:`johnson_models` is."""
    models = johnson_models(marginals)
    if models is None:
        return None
    track, slider, slope_variance = models
    covariance = np.asarray(scales["gradient_covariance"], dtype=float) / unit**2
    return ec_summary(
        lambda: TranslatedEC.rectangle(
            track, slider, scales["Lx"], scales["Ly"], covariance / slope_variance
        )
    )


def johnson_models(
    marginals: tuple[EmpiricalHeights, EmpiricalHeights],
) -> tuple[Translated, Translated, float] | None:
    """Measured heights as translated fields, for the EC prediction: each body the Johnson
    translation of its sample's skewness and kurtosis (:func:`clrough.model.check_heights`)
    at its rms ``s``, and their gradient factor ``sum(s**2 E[T'(Z)**2])``: the composite's
    gradient covariance over it is the underlying Gaussian fields', taken equal for both
    (the GKF's assumption). None where a body's moments are outside Johnson's domain or not
    recorded."""
    bodies, slope_variance = [], 0.0
    for m in marginals:
        if m.moments is None:
            return None
        try:
            fit = check_heights(m.moments["skewness"], m.moments["kurtosis"])
        except ParameterError:  # outside the family: no translated-field model of it
            return None
        std = m.moments["std"]
        bodies.append(gaussian(std) if fit is None else johnson(fit.record(), std))
        slope_variance += std**2 * (1.0 if fit is None else fit.record()["slope_factor"])
    return bodies[0], bodies[1], slope_variance


UNLIKE_TRACK = {"slider_alpha", "slider_b", "slider_rq"}
"""Parameters of a slider whose PSD is not its track's."""


def height_marginals(case: Case) -> tuple[Marginal, Marginal] | None:
    """The track's and the slider's outward heights in units of d0's unit, or None (Gaussian
    heights, or a measured run's summary without them).

    A measured run: the :class:`clrough.evt.EmpiricalHeights` of ``summary["measured"]
    ["heights"]``. A synthetic run of skewness and kurtosis other than (0, 3): both bodies
    the Johnson translation that ran (``summary["heights"]``, :func:`clrough.evt.johnson`),
    each of rms ``1/sqrt(2)`` Rq* (the slider seen from the track ``-T(-g)``: outward
    ``T(-g)``, the law of ``T(g)``); None for a slider of its own PSD (``UNLIKE_TRACK``: the
    theories assume two bodies of one law) or a curved one (its form, not its heights'
    distribution, sets d0)."""
    if case.summary.get("footprint") is not None:  # a curved slider: its form decides d0
        return None
    if case.is_measured:
        record = case.summary["measured"].get("heights", {"omitted": "an older run"})
        if "omitted" in record:
            return None
        track, slider = (EmpiricalHeights.from_record(record[body]) for body in ("track", "slider"))
        return track, slider
    record = case.summary.get("heights")
    if record is None or UNLIKE_TRACK & set(case.params):
        return None
    body = johnson(record, 1 / np.sqrt(2.0))
    return body, body


# --- given surfaces: the spread of the predictions over the estimators of their scales ---


def _has_scales(case: Case) -> bool:
    """Whether the case is of given surfaces whose summary has ``measured.scales``."""
    return case.is_measured and "scales" in case.summary.get("measured", {})


def scale_errors_text(result: dict) -> str:
    """The systematic error of each prediction's mean and std over the scale estimators, as
    lines (empty without one)."""
    errors = result.get("scale_systematic")
    if errors is None:
        return ""
    names = ", ".join(errors["predictions"])
    lines = [
        f"systematic error of the predictions over the scale estimators ({names}; "
        f"estimator {errors['estimator']}):"
    ]
    for name, row in errors["spread"].items():
        lines.append(
            f"  {name}: "
            + ", ".join(
                f"{k} +-{row[k]['systematic']:.3g} ({row[k]['low']:.4f}..{row[k]['high']:.4f})"
                for k in ("mean", "std")
            )
        )
    return "\n".join(lines)


def relative_difference(
    predicted: dict[str, float], measured: dict[str, float]
) -> dict[str, float]:
    """``(theory - simulation)/|simulation|`` of each moment the simulation measured."""
    return {k: (predicted[k] - measured[k]) / abs(measured[k]) for k in measured}


def analyze_case(case: Case, **spectral: Any) -> dict:
    """:func:`clrough.analysis.analyze` of a case, with each theory's prediction and its
    relative difference ``(theory - simulation)/|simulation|`` from the measured moments,
    and (the PSD model's runs) the grid's estimated bias (:func:`clrough.analysis.grid_bias`).
    ``spectral``: the PSD estimator's choices, ``nperseg``, ``window`` and ``psd_cut``."""
    result = analyze(
        case.d0,
        case.dU,
        ks_tilde=case.ks_tilde,
        b=case.params.get("b"),
        L_tilde=case.theory_L_tilde,
        delta_z=case.delta_z,
        **spectral,
    )
    measured = {k: result["moments"][k]["value"] for k in MOMENTS}
    result["theory"] = theory(case)
    result["relative_difference"] = {
        name: relative_difference(row, measured) for name, row in result["theory"].items()
    }
    if case.params.get("model") == "psd":
        result["grid_bias"] = grid_bias(measured["mean"], case.dU)
    result["run"] = {
        k: case.summary[k]
        for k in ("params", "N", "delta_z", "device", "fft_backend", "scan_method", "version")
    }
    if case.tilt is not None:
        result["tilt"] = analyze_tilt_case(case)
    if _has_scales(case):
        result["scale_systematic"] = scale_systematic(
            case.summary["measured"], lambda scales: nongaussian_theory(case, scales)
        )
    return result


TILT_RANKS = (1, 2, 3)


def analyze_tilt_case(case: Case) -> dict:
    """:func:`clrough.analysis.analyze_tilt` of a tilted case, with the mean, std and skew
    of the k-th highest of the case's N independent points (``OrderStatistic``, k = 1, 2, 3:
    for scale) and the Poisson-limit prediction ``clrough.evt.tilt_prediction`` (with and
    without the paper's +1/2), with their relative differences."""
    arrays = case.tilt
    assert arrays is not None  # analyze_case calls it for a tilted case only
    tilt = analyze_tilt(arrays["d_tilt"], arrays["tilt_angles"], arrays["support_count"], case.dU)
    measured = {k: tilt["moments"][k]["value"] for k in MOMENTS}
    theory = {
        "EVT tilt": tilt_prediction(case.N),
        "EVT+1/2 tilt": tilt_prediction(case.N, offset=0.5),
        **{
            f"k = {k} highest": OrderStatistic(case.N, k).summary()
            for k in TILT_RANKS
            if k <= case.N
        },
    }
    tilt["theory"] = rescaled(theory, rq_star_in_d0_unit(case))
    tilt["relative_difference"] = {
        name: relative_difference(row, measured) for name, row in tilt["theory"].items()
    }
    return tilt


def analyze_run(
    path: str | Path, key: tuple[float, float, float] | None = None, **spectral: object
) -> dict:
    """Analyse a run folder, or one case of a campaign store; write its analysis atomically
    (``analysis.json`` in the run folder, listed in its manifest, the folder locked from the
    read to the write; ``analysis/<case>.json`` in the store) and return its content, with
    ``written_to``.

    ``key``: ``(alpha, b, L_tilde)`` of the store's case (needless if it holds only one);
    ``spectral``: the PSD estimator's choices (:func:`analyze_case`).
    """
    path = Path(path)
    if (path / "draws").is_dir():
        folder = check_output_path(path / "analysis", "DIR")  # before the analysis
        case = store_case(path, key)
        extras = "".join(
            f"-{k}{v:g}" if isinstance(v, float) else f"-{v}" for k, v in case.extras.items()
        )
        target = folder / ("alpha{:g}-b{:g}-L{:g}".format(*case.key) + f"{extras}.json")
        folder.mkdir(exist_ok=True)
        result = analyze_case(case, **spectral)
        save_json(target, result)
        return {**result, "written_to": str(target)}
    if key is not None:
        raise ParameterError("key", "given only for a campaign store", key)
    with output_lock(path, "DIR"):
        result = analyze_case(Case.read(path), **spectral)
        add_to_folder(path, ANALYSIS, result)
    return {**result, "written_to": str(path / ANALYSIS)}


def comparison_table(result: dict) -> str:
    """The simulation against every theory, as text (and the tilted slider against the top
    order statistics, when the case has one)."""
    measured = {k: result["moments"][k]["value"] for k in MOMENTS}
    table = format_table(result["theory"], measured) + _confidence_line(result)
    if "tilt" not in result:
        return table
    tilt = result["tilt"]
    measured = {k: tilt["moments"][k]["value"] for k in MOMENTS}
    fractions = ", ".join(f"{100 * f:.1f} %" for f in tilt["support_fractions"].values())
    return (
        f"{table}\n\ntilted slider (d_tilt / Rq*; resting on 1, 2, 3 points: {fractions})\n"
        + format_table(tilt["theory"], measured)
    )


def _confidence_line(result: dict) -> str:
    """The simulation's moments with their spread over draws and bootstrap interval (a
    line after the table; none for one draw)."""
    ci = result.get("confidence")
    if ci is None:
        return ""
    moments = result["moments"]
    return (
        f"\nsimulation, spread over draws and {100 * ci['confidence']:g} % bootstrap "
        "interval: "
        + "; ".join(
            f"{k} {moments[k]['value']:.4f} +- {moments[k]['spread']:.2g} "
            f"[{ci[k]['low']:.4f}, {ci[k]['high']:.4f}]"
            for k in MOMENTS
        )
    )


SUMMARY_COLUMNS = [
    "alpha",
    "b",
    "L_tilde",
    "slider_form",
    *CASE_AXES,  # a case's extra axes (empty where it records none)
    "N",
    "delta_z",
    "draws",
    "mean",
    "mean_spread",
    "std",
    "std_spread",
    "skew",
    "skew_spread",
    "evt_half_mean",
    "evt_half_std",
    "evt_half_skew",
    "preumont_mean",
    "preumont_std",
    "euler_mean",
    "euler_std",
    "euler_skew",
    "alpha_star",
    "kl_star",
    "lambda0_star",
    "delta_star",
    "standard_error",
    "target_se",
    "stop_reason",
]


def summary_row(case: Case) -> dict:
    """One summary.csv row of a case: its extra axes, statistics, theories, spectral parameters, the
    standard error of the mean of d0 (Rq*, nan for one draw) and, for a campaign with a
    target, the target in Rq* and why the case stopped (:mod:`clrough.target`)."""
    result = analyze_case(case)
    th, spectral = result["theory"], result["spectral"]
    row = {
        "alpha": case.alpha,
        "b": case.b,
        "L_tilde": case.L_tilde,
        **{name: case.extras.get(name, "") for name in ("slider_form", *CASE_AXES)},
        "N": case.N,
        "delta_z": case.delta_z,
        "draws": case.draws,
    }
    for k in MOMENTS:
        row[k], row[f"{k}_spread"] = case.value(k), case.spread(k)
        row[f"evt_half_{k}"] = th["EVT+1/2"][k]
        row[f"euler_{k}"] = th["Euler characteristic"][k]
    row["preumont_mean"], row["preumont_std"] = th["Preumont"]["mean"], th["Preumont"]["std"]
    row.update(
        {
            "alpha_star": spectral["alpha_star"]["value"],
            "kl_star": spectral["kl_star_variance"]["value"],
            "lambda0_star": spectral["lambda0_star"]["value"],
            "delta_star": spectral["delta_star"]["value"],
        }
    )
    target = case.summary.get("target") or {}  # none: the target's columns left empty
    row.update(
        standard_error=standard_error(draw_means(case.d0)),
        target_se=target.get("threshold", ""),
        stop_reason=target.get("reason", ""),
    )
    return row


def collect(root: str | Path) -> Path:
    """Rebuild ``summary.csv`` of the store at ``root`` from its draws; returns its path.

    Files it cannot use are reported (warnings of this module's logger) and left out; a
    ParameterError if ``root`` is no store, or its ``summary.csv`` is not clrough's.
    """
    found, rejected = cases(root)
    Store(root).check_own_files()
    for reason in rejected:
        log.warning("%s; left out of summary.csv", reason)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=SUMMARY_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for case in found:
        writer.writerow(
            {k: f"{v:.10g}" if isinstance(v, float) else v for k, v in summary_row(case).items()}
        )
    path = Path(root) / SUMMARY
    write_bytes(path, buffer.getvalue().encode())
    return path

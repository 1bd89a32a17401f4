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
from .evt import OrderStatistic, format_table, predictions, tilt_prediction
from .io import add_to_folder, check_output_path, output_lock, save_json, write_bytes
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


def store_case(path: str | Path, key: tuple[float, float, float] | None = None) -> Case:
    """The case ``key = (alpha, b, L_tilde)`` of the store at ``path`` (needless if it holds
    only one)."""
    found = load_cases(path)
    listed = "; ".join("{:g},{:g},{:g}".format(*c.key) for c in sorted(found, key=_key))
    if key is None:
        if len(found) != 1:
            raise ParameterError("key", f"given, ALPHA,B,L: the store holds {len(found)} "
                                 f"cases ({listed})")
        return found[0]
    hits = [c for c in found if np.allclose(c.key, key, rtol=1e-9, atol=0)]
    if len(hits) != 1:
        raise ParameterError("key", f"one of the store's cases: {listed}",
                             ",".join(f"{v:g}" for v in key))
    return hits[0]


def _key(case: Case) -> tuple[float, float, float]:
    return case.key


def theory(case: Case) -> dict[str, dict[str, float]]:
    """Every theory's (mean, std, skew) for the case's N, delta_z and L_tilde."""
    return predictions(N=case.N, delta=case.delta_z, L_tilde=case.theory_L_tilde)


def relative_difference(predicted: dict[str, float],
                        measured: dict[str, float]) -> dict[str, float]:
    """``(theory - simulation)/|simulation|`` of each moment the simulation measured."""
    return {k: (predicted[k] - measured[k]) / abs(measured[k]) for k in measured}


def analyze_case(case: Case, **spectral: Any) -> dict:
    """:func:`clrough.analysis.analyze` of a case, with each theory's prediction and its
    relative difference ``(theory - simulation)/|simulation|`` from the measured moments,
    and (the PSD model's runs) the grid's estimated bias (:func:`clrough.analysis.grid_bias`).
    ``spectral``: the PSD estimator's choices, ``nperseg``, ``window`` and ``psd_cut``."""
    result = analyze(case.d0, case.dU, ks_tilde=case.ks_tilde, b=case.params.get("b"),
                     L_tilde=case.theory_L_tilde, delta_z=case.delta_z, **spectral)
    measured = {k: result["moments"][k]["value"] for k in MOMENTS}
    result["theory"] = theory(case)
    result["relative_difference"] = {name: relative_difference(row, measured)
                                     for name, row in result["theory"].items()}
    if case.params.get("model") == "psd":
        result["grid_bias"] = grid_bias(measured["mean"], case.dU)
    result["run"] = {k: case.summary[k] for k in ("params", "N", "delta_z", "device",
                                                  "fft_backend", "scan_method", "version")}
    if case.tilt is not None:
        result["tilt"] = analyze_tilt_case(case)
    return result


TILT_RANKS = (1, 2, 3)


def analyze_tilt_case(case: Case) -> dict:
    """:func:`clrough.analysis.analyze_tilt` of a tilted case, with the mean, std and skew
    of the k-th highest of the case's N independent points (``OrderStatistic``, k = 1, 2, 3:
    for scale) and the Poisson-limit prediction ``clrough.evt.tilt_prediction`` (with and
    without the paper's +1/2), with their relative differences."""
    arrays = case.tilt
    assert arrays is not None  # analyze_case calls it for a tilted case only
    tilt = analyze_tilt(arrays["d_tilt"], arrays["tilt_angles"], arrays["support_count"],
                        case.dU)
    measured = {k: tilt["moments"][k]["value"] for k in MOMENTS}
    tilt["theory"] = {"EVT tilt": tilt_prediction(case.N),
                      "EVT+1/2 tilt": tilt_prediction(case.N, offset=0.5),
                      **{f"k = {k} highest": OrderStatistic(case.N, k).summary()
                         for k in TILT_RANKS if k <= case.N}}
    tilt["relative_difference"] = {name: relative_difference(row, measured)
                                   for name, row in tilt["theory"].items()}
    return tilt


def analyze_run(path: str | Path, key: tuple[float, float, float] | None = None,
                **spectral: object) -> dict:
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
        target = folder / "alpha{:g}-b{:g}-L{:g}.json".format(*case.key)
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
    return (f"{table}\n\ntilted slider (d_tilt / Rq*; resting on 1, 2, 3 points: {fractions})\n"
            + format_table(tilt["theory"], measured))


def _confidence_line(result: dict) -> str:
    """The simulation's moments with their spread over draws and bootstrap interval (a
    line after the table; none for one draw)."""
    ci = result.get("confidence")
    if ci is None:
        return ""
    moments = result["moments"]
    return (f"\nsimulation, spread over draws and {100 * ci['confidence']:g} % bootstrap "
            "interval: " + "; ".join(
                f"{k} {moments[k]['value']:.4f} +- {moments[k]['spread']:.2g} "
                f"[{ci[k]['low']:.4f}, {ci[k]['high']:.4f}]" for k in MOMENTS))


SUMMARY_COLUMNS = [
    "alpha", "b", "L_tilde", "N", "delta_z", "draws",
    "mean", "mean_spread", "std", "std_spread", "skew", "skew_spread",
    "evt_half_mean", "evt_half_std", "evt_half_skew", "preumont_mean", "preumont_std",
    "euler_mean", "euler_std", "euler_skew",
    "alpha_star", "kl_star", "lambda0_star", "delta_star",
    "standard_error", "target_se", "stop_reason"]


def summary_row(case: Case) -> dict:
    """One summary.csv row of a case: statistics, theories, spectral parameters, the
    standard error of the mean of d0 (Rq*, nan for one draw) and, for a campaign with a
    target, the target in Rq* and why the case stopped (:mod:`clrough.target`)."""
    result = analyze_case(case)
    th, spectral = result["theory"], result["spectral"]
    row = {"alpha": case.alpha, "b": case.b, "L_tilde": case.L_tilde, "N": case.N,
           "delta_z": case.delta_z, "draws": case.draws}
    for k in MOMENTS:
        row[k], row[f"{k}_spread"] = case.value(k), case.spread(k)
        row[f"evt_half_{k}"] = th["EVT+1/2"][k]
        row[f"euler_{k}"] = th["Euler characteristic"][k]
    row["preumont_mean"], row["preumont_std"] = th["Preumont"]["mean"], th["Preumont"]["std"]
    row.update({"alpha_star": spectral["alpha_star"]["value"],
                "kl_star": spectral["kl_star_variance"]["value"],
                "lambda0_star": spectral["lambda0_star"]["value"],
                "delta_star": spectral["delta_star"]["value"]})
    target = case.summary.get("target") or {}  # none: the target's columns left empty
    row.update(standard_error=standard_error(draw_means(case.d0)),
               target_se=target.get("threshold", ""), stop_reason=target.get("reason", ""))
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
        writer.writerow({k: f"{v:.10g}" if isinstance(v, float) else v
                         for k, v in summary_row(case).items()})
    path = Path(root) / SUMMARY
    write_bytes(path, buffer.getvalue().encode())
    return path

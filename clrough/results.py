"""Reading a run folder (``d0.npy`` + ``summary.json``) and writing its ``analysis.json``."""

import json
import sys
from pathlib import Path

import numpy as np

from .analysis import analyze
from .errors import ParameterError
from .evt import format_table, predictions
from .io import save_json, verify_folder

RUN_HINT = ("a folder written by `clrough simulate` (with summary.json, d0.npy and "
            "manifest.json)")


def load_run(path):
    """``(d0, summary)`` of a run folder; a clear ParameterError if it is not a complete run."""
    path = Path(path)
    if not path.is_dir():
        raise ParameterError("DIR", RUN_HINT, str(path))
    verify_folder(path, ["summary.json", "d0.npy", "contacts.npy"])
    try:
        summary = json.loads((path / "summary.json").read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ParameterError("DIR", RUN_HINT, str(path)) from exc
    draws, positions = summary["params"]["draws"], summary["grid"]["positions"]
    allowed = f"a float32 array of shape ({draws}, {positions}) as summary.json says"
    try:
        d0 = np.load(path / "d0.npy", allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise ParameterError("d0.npy", allowed, str(path / "d0.npy")) from exc
    if d0.dtype != np.float32 or d0.shape != (draws, positions) or not np.isfinite(d0).all():
        raise ParameterError("d0.npy", allowed, str(path / "d0.npy"))
    return d0, summary


def load_contacts(path, d0):
    """The run's contact points (int32 (draws, positions, 2)) if it recorded them, else None."""
    path = Path(path) / "contacts.npy"
    if not path.exists():
        return None
    try:
        contacts = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise ParameterError("contacts.npy", "an int32 array as written by clrough simulate",
                             str(path)) from exc
    if contacts.shape != (*d0.shape, 2):
        raise ParameterError("contacts.npy", f"of shape {(*d0.shape, 2)}", str(path))
    return contacts


def load_cases(path):
    """``[(d0, summary, contacts), ...]`` of a campaign store or of one run folder."""
    from .store import cases
    path = Path(path)
    if (path / "draws").is_dir():
        found, corrupt = cases(path)
        for reason in corrupt:
            print(f"clrough: {reason}; left out", file=sys.stderr)
        return found
    d0, summary = load_run(path)
    return [(d0, summary, load_contacts(path, d0))]


def theory(summary):
    """Every theory's (mean, std, skew) for the run's N, delta_z and L_tilde."""
    params = summary["params"]
    return predictions(N=summary["N"], delta=summary.get("delta_z"),
                       L_tilde=params.get("L_tilde"))


def analyze_run(path, case=None):
    """Analyse a run folder, or one case of a campaign store; write its analysis atomically
    (``analysis.json`` in the run folder, ``analysis/<case>.json`` in the store) and return
    its content.

    ``case``: ``(alpha, b, L_tilde)`` of the store's case (needless if it holds only one).
    Adds to :func:`clrough.analysis.analyze` each theory's prediction and its relative
    difference ``(theory - simulation)/|simulation|`` from the measured mean, std, skew.
    """
    path = Path(path)
    if (path / "draws").is_dir():
        d0, summary, _ = store_case(path, case)
        target = path / "analysis" / "alpha{:g}-b{:g}-L{:g}.json".format(*_case_of(summary))
        target.parent.mkdir(exist_ok=True)
    else:
        if case is not None:
            raise ParameterError("--case", "given only for a campaign store", case)
        d0, summary = load_run(path)
        target = path / "analysis.json"
    result = analyze_summary(d0, summary)
    save_json(target, result)
    result["written_to"] = str(target)
    return result


def _case_of(summary):
    p = summary["params"]
    return p["alpha"], p["b"], p["L_tilde"]


def store_case(path, case=None):
    """``(d0, summary, contacts)`` of the case ``(alpha, b, L_tilde)`` of the store at
    ``path``."""
    found = load_cases(path)
    cases = sorted(_case_of(s) for _, s, _ in found)
    listed = "; ".join("{:g},{:g},{:g}".format(*c) for c in cases)
    if case is None:
        if len(found) != 1:
            raise ParameterError("--case", f"one of the store's cases ALPHA,B,L: {listed}")
        return found[0]
    hits = [f for f in found if np.allclose(_case_of(f[1]), case, rtol=1e-9, atol=0)]
    if len(hits) != 1:
        raise ParameterError("--case", f"one of the store's cases: {listed}",
                             ",".join(f"{v:g}" for v in case))
    return hits[0]


def analyze_summary(d0, summary):
    """:func:`clrough.analysis.analyze` of a run's or case's traces, with the theories."""
    params, grid = summary["params"], summary["grid"]
    result = analyze(d0, grid["dU"], ks_tilde=grid["ks_tilde"], b=params.get("b"),
                     L_tilde=params.get("L_tilde"), delta_z=summary.get("delta_z"))
    measured = {k: result["moments"][k]["value"] for k in ("mean", "std", "skew")}
    result["theory"] = theory(summary)
    result["relative_difference"] = {
        name: {k: (row[k] - measured[k]) / abs(measured[k]) for k in measured}
        for name, row in result["theory"].items()}
    result["run"] = {k: summary[k] for k in ("params", "N", "delta_z", "device", "fft_backend",
                                             "scan_method", "version")}
    return result


def comparison_table(result):
    """The simulation against every theory, as text."""
    measured = {k: result["moments"][k]["value"] for k in ("mean", "std", "skew")}
    return format_table(result["theory"], measured)

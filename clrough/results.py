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


def analyze_run(path):
    """Analyse a run folder, write ``analysis.json`` there atomically, return its content.

    Adds to :func:`clrough.analysis.analyze` each theory's prediction and its relative
    difference ``(theory - simulation)/|simulation|`` from the measured mean, std, skew.
    """
    d0, summary = load_run(path)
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
    save_json(Path(path) / "analysis.json", result)
    return result


def comparison_table(result):
    """The simulation against every theory, as text."""
    measured = {k: result["moments"][k]["value"] for k in ("mean", "std", "skew")}
    return format_table(result["theory"], measured)

"""Theory against simulation for curved sliders, smooth tips and sliders unlike their track
(issue 22, docs/curved.md "Theory"): mean, std and skewness of d0_tilde over a sweep of
R_tilde from the stylus regime to flat, the smooth tip, and unlike (slider, track) pairs.

Each case is simulated by ``clrough simulate`` (alpha = 4, b = 0.46) until the standard error
of the mean of d0_tilde is 0.5 % of the mean (``--target-se 0.5%``, at most ``MAX_DRAWS``), then
set beside every prediction (``clrough.evt.predictions`` with the case's form, radius and the
composite spectrum's N), the simulation's moments pooled over draws and positions (the
one-position marginal the theories predict) with jackknife standard errors. Writes
``bench/results/curved_theory.json`` and prints the markdown table pasted into
docs/curved.md.

    python bench/curved_theory.py            # the whole table (about 5 min on 2 cores)
    python bench/curved_theory.py --only 3   # the cases whose label contains "3"
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import stats

from clrough.analysis import grid_bias
from clrough.evt import predictions

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import RESULTS, machine  # noqa: E402

MAX_DRAWS = 3000
JACKKNIFE_GROUPS = 20
TARGET = "0.5%"  # half the 1 %: the sequential stop's standard error is itself noisy
BASE = ["--alpha", "4", "--b", "0.46"]
CASES = [  # label, L_tilde, extra simulate options
    ("sphere R=0.3", 8, ["--slider-form", "sphere", "--slider-radius", "0.3"]),
    ("sphere R=1", 8, ["--slider-form", "sphere", "--slider-radius", "1"]),
    ("sphere R=3", 16, ["--slider-form", "sphere", "--slider-radius", "3"]),
    ("sphere R=10", 16, ["--slider-form", "sphere", "--slider-radius", "10"]),
    ("sphere R=30", 16, ["--slider-form", "sphere", "--slider-radius", "30"]),
    ("sphere R=100", 16, ["--slider-form", "sphere", "--slider-radius", "100"]),
    ("sphere R=1000", 16, ["--slider-form", "sphere", "--slider-radius", "1000"]),
    ("flat", 16, []),
    ("cylinder-x R=10", 16, ["--slider-form", "cylinder-x", "--slider-radius", "10"]),
    ("smooth tip R=3", 16, ["--slider-form", "sphere", "--slider-radius", "3", "--slider-rq", "0"]),
    (
        "smooth tip R=30",
        16,
        ["--slider-form", "sphere", "--slider-radius", "30", "--slider-rq", "0"],
    ),
    ("smooth flat", 16, ["--slider-rq", "0"]),
    ("flat, slider rq 1/3", 16, ["--slider-rq", "0.333333333333"]),
    ("flat, slider rq 3", 16, ["--slider-rq", "3"]),
    ("flat, slider alpha 3 b 0.2", 16, ["--slider-alpha", "3", "--slider-b", "0.2"]),
]
SHOWN = (
    "EVT+1/2",
    "Euler characteristic",
    "EVT curved",
    "EVT+1/2 curved",
    "EVT curved + EC shift",
    "EC curved",
)


def simulate(L_tilde: float, extra: list[str], folder: Path) -> dict:
    """One case's summary.json (and the command's wall time)."""
    command = [
        sys.executable,
        "-m",
        "clrough",
        "simulate",
        *BASE,
        "--L",
        str(L_tilde),
        *extra,
        "--target-se",
        TARGET,
        "--max-draws",
        str(MAX_DRAWS),
        "--seed",
        "22",
        "--out",
        str(folder),
        "-q",
    ]
    t0 = time.perf_counter()
    subprocess.run(command, check=True)
    summary = json.loads((folder / "summary.json").read_text())
    return {
        "command": " ".join(command[2:]),
        "wall_s": time.perf_counter() - t0,
        "summary": summary,
        "d0": np.load(folder / "d0.npy"),
    }


def theory(summary: dict) -> dict:
    """Every prediction for the case: the composite spectrum's N (L_tilde in its lambda0)
    and, curved, the form and R_tilde."""
    params = summary["params"]
    L_c = float(np.sqrt(np.pi * summary["N"] / 4.0))
    return predictions(
        N=summary["N"],
        delta=summary["delta_z"],
        L_tilde=L_c,
        form=params.get("slider_form", "flat"),
        R_tilde=params.get("slider_radius"),
    )


def pooled(d0: np.ndarray) -> dict:
    """Mean, std and skewness of every value of ``d0`` (draws, positions) together: the
    one-position marginal the theories predict (a draw's own std misses the spread of its
    mean: its slider's roughness near the apex is fixed along u)."""
    x = d0.astype(np.float64).ravel()
    return {"mean": float(x.mean()), "std": float(x.std()), "skew": float(stats.skew(x))}


def jackknife(d0: np.ndarray, groups: int = JACKKNIFE_GROUPS) -> dict:
    """Standard errors of :func:`pooled`'s moments, by the delete-a-group jackknife over
    the draws (independent; the positions of a draw are not)."""
    parts = np.array_split(np.arange(len(d0)), min(groups, len(d0)))
    leave = [pooled(np.delete(d0, part, axis=0)) for part in parts]
    g = len(parts)
    return {
        k: float(
            np.sqrt(
                (g - 1)
                / g
                * np.sum((np.array([r[k] for r in leave]) - np.mean([r[k] for r in leave])) ** 2)
            )
        )
        for k in ("mean", "std", "skew")
    }


def record(label: str, L_tilde: float, run: dict) -> dict:
    """What the table keeps of a simulated case."""
    s = run["summary"]
    draws = s["params"]["draws"]
    measured, se = pooled(run["d0"]), jackknife(run["d0"])
    return {
        "label": label,
        "L_tilde": L_tilde,
        "draws": draws,
        "R_tilde": s["params"].get("slider_radius"),
        "form": s["params"].get("slider_form", "flat"),
        "summary": {
            k: s.get(k) for k in ("params", "N", "delta_z", "footprint", "slider", "device", "grid")
        },
        "measured": measured,
        "standard_error": se,
        "per_draw_moments": {k: s[k] for k in ("mean", "std", "skew")},
        "grid_bias": grid_bias(measured["mean"], s["grid"]["dU"])["mean_bias"],
        "command": run["command"],
        "wall_s": run["wall_s"],
    }


def markdown(rows: list[dict]) -> str:
    """The table: per case the simulation's pooled moments (± standard error) and each
    shown prediction; † marks a square whose edge is within the contact's reach (the
    footprint check's warning: the theories take the finite square exactly)."""
    head = "| case | L̃ | draws | simulation mean / std / skew | " + " | ".join(SHOWN) + " |"
    lines = [head, "|" + "---|" * (4 + len(SHOWN))]
    for r in rows:
        m, e = r["measured"], r["standard_error"]
        sim = (
            f"{m['mean']:.3f} ± {e['mean']:.3f} / {m['std']:.3f} ± {e['std']:.3f} / "
            f"{m['skew']:.2f} ± {e['skew']:.2f}"
        )
        cells = []
        for name in SHOWN:
            t = r["theory"].get(name)
            cells.append(
                "—" if t is None else f"{t['mean']:.3f} / {t['std']:.3f} / {t['skew']:.2f}"
            )
        footprint = r["summary"]["footprint"]
        flag = "" if not footprint or footprint["ok"] else " †"
        lines.append(
            f"| {r['label']}{flag} | {r['L_tilde']:g} | {r['draws']} | {sim} | "
            + " | ".join(cells)
            + " |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--only",
        help="simulate the cases whose label contains this text "
        "(the others kept from the last results)",
    )
    parser.add_argument(
        "--theory-only",
        action="store_true",
        help="simulate nothing: the predictions again, for the saved cases",
    )
    args = parser.parse_args()
    out = RESULTS / "curved_theory.json"
    kept = {r["label"]: r for r in json.loads(out.read_text())["rows"]} if out.exists() else {}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n, (label, L_tilde, extra) in enumerate(CASES):
            if args.theory_only or (args.only and args.only not in label):
                if label in kept:
                    rows.append(kept[label])
                continue
            rows.append(record(label, L_tilde, simulate(L_tilde, extra, Path(tmp) / str(n))))
            print(f"{label}: {rows[-1]['draws']} draws, {rows[-1]['wall_s']:.0f} s", flush=True)
            save(out, rows, None)
    for r in rows:
        r["theory"] = theory(r["summary"])
    table = markdown(rows)
    save(out, rows, table)
    print(table)


def save(out: Path, rows: list[dict], table: str | None) -> None:
    RESULTS.mkdir(exist_ok=True)
    out.write_text(
        json.dumps({"machine": machine(), "rows": rows, "markdown": table}, indent=1, default=float)
    )


if __name__ == "__main__":
    main()

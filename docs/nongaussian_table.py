"""Theory against simulation for non-Gaussian heights: ``python docs/nongaussian_table.py
[OUT.json] [--draws D]`` (the table of docs/nongaussian.md, section Theory; default
``docs/nongaussian_table.json``).

Over (skewness, kurtosis) of both surfaces' heights at two slider sizes L_tilde, with
``alpha = 3.2, b = 0.46`` (the paper's worked case) and ``draws`` draws per case (seeds
fixed): the simulation's mean, std and skewness of d0_tilde over all positions of all draws,
with standard errors by the delete-one-draw jackknife (draws are independent, positions
within one are not), beside the Gaussian EVT + 1/2, the Gaussian Euler characteristic, the
non-Gaussian EVT (with and without + 1/2) and the EC prediction of translated fields.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from pathlib import Path

import numpy as np
from scipy import stats

from clrough.evt import johnson, nongaussian_predictions, predictions
from clrough.model import Model
from clrough.simulate import simulate

CASES = [(0.0, 3.0), (0.0, 6.0), (-1.0, 5.0), (-2.0, 9.0), (-3.0, 12.0), (1.0, 4.0)]
"""(skewness, kurtosis): the Gaussian, a symmetric heavy tail, honed/ground-like negative
skewness up to the family's edge at S = -3, and a positive skewness."""
L_TILDES = (10.0, 30.0)
ALPHA, B = 3.2, 0.46
THEORIES = ("EVT+1/2", "Euler characteristic", "NG EVT", "NG EVT+1/2", "NG EC")


def pooled(d0: np.ndarray) -> dict[str, float]:
    """Mean, std and skewness over all positions of all draws."""
    x = d0.ravel()
    return {"mean": float(x.mean()), "std": float(x.std()), "skew": float(stats.skew(x))}


def jackknife(d0: np.ndarray) -> dict[str, float]:
    """Delete-one-draw jackknife standard errors of :func:`pooled`'s statistics."""
    n = len(d0)
    rows = np.array([list(pooled(np.delete(d0, i, axis=0)).values()) for i in range(n)])
    se = np.sqrt((n - 1) / n * ((rows - rows.mean(axis=0)) ** 2).sum(axis=0))
    return dict(zip(("mean", "std", "skew"), map(float, se)))


def case(skewness: float, kurtosis: float, L_tilde: float, draws: int, seed: int) -> dict:
    """One row: the simulation and every theory."""
    model = Model.from_dimensionless(ALPHA, B, L_tilde, skewness=skewness, kurtosis=kurtosis)
    start = time.perf_counter()
    run = simulate(model, draws=draws, seed=seed)
    seconds, d0 = time.perf_counter() - start, run.d0
    N = 4 / math.pi * L_tilde**2
    gauss = predictions(N=N, L_tilde=L_tilde)
    theory = {name: gauss[name] for name in THEORIES if name in gauss}
    if model.marginal is None:
        body = None
        theory.update({"NG EVT": gauss["EVT"], "NG EVT+1/2": gauss["EVT+1/2"],
                       "NG EC": gauss["Euler characteristic"]})
    else:
        body = johnson(model.marginal.record(), 1 / math.sqrt(2.0))
        theory.update(nongaussian_predictions(body, body, N=N, L_tilde=L_tilde))
    return {"skewness": skewness, "kurtosis": kurtosis, "L_tilde": L_tilde, "N": N,
            "draws": draws, "seed": seed, "positions": int(d0.shape[1]),
            "simulate_s": seconds, "device": run.summary["device"],
            "simulation": pooled(d0), "standard_error": jackknife(d0),
            "theory": theory}


def markdown(rows: list[dict]) -> str:
    """The table: per case the simulation (with standard errors) and each theory's mean,
    std and skewness."""
    head = ("| S | K | L̃ | simulation mean / std / skew | " + " | ".join(THEORIES) + " |")
    lines = [head, "|" + "---|" * (4 + len(THEORIES))]
    for r in rows:
        sim, se = r["simulation"], r["standard_error"]
        cells = [f"{r['skewness']:g}", f"{r['kurtosis']:g}", f"{r['L_tilde']:g}",
                 " / ".join(f"{sim[k]:.4g} ± {se[k]:.2g}" for k in ("mean", "std", "skew"))]
        cells += [" / ".join(f"{r['theory'][t][k]:.4g}" for k in ("mean", "std", "skew"))
                  for t in THEORIES]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default=str(Path(__file__).with_name(
        "nongaussian_table.json")))
    parser.add_argument("--draws", type=int, default=96)
    args = parser.parse_args()
    rows = []
    for i, (L_tilde, (s, k)) in enumerate((L, c) for L in L_TILDES for c in CASES):
        rows.append(case(s, k, L_tilde, args.draws, seed=1000 + i))
        print(markdown(rows[-1:]).splitlines()[-1], flush=True)
    record = {"alpha": ALPHA, "b": B, "machine": platform.platform(),
              "processor": platform.processor(), "rows": rows, "markdown": markdown(rows)}
    Path(args.out).write_text(json.dumps(record, indent=2) + "\n")
    print(record["markdown"])


if __name__ == "__main__":
    main()

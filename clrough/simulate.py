"""One run: several draws of (slider, track), their d0 traces, and the run's summary.

The results contract, read by analysis, campaigns and figures:

- ``d0.npy``: float32 d0_tilde = d0 / (sqrt(2) Rq), shape (draws, positions);
- ``summary.json``: parameters, grid, statistics, device, FFT backend, scan method, timings.
"""

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from . import __version__
from .analysis import moments
from .device import Device
from .errors import ParameterError
from .io import save_json, save_npy
from .plan import check_fits, make_plan
from .scan import Scanner
from .surface import SurfaceGenerator, WhiteNoise

SCHEMA_VERSION = 1


@dataclass
class Run:
    """The d0_tilde traces (float32, (draws, positions)) and the summary of a run."""

    d0: np.ndarray
    summary: dict
    surfaces: list = field(default_factory=list)
    contacts: np.ndarray = None  # int32 (draws, positions, 2): slider indices (i, j) of d0

    def write(self, out):
        """Write ``d0.npy``, surfaces if kept, then ``summary.json`` last, each atomically."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        for draw, (slider, track) in enumerate(self.surfaces):
            save_npy(out / f"slider_{draw:04d}.npy", slider)
            save_npy(out / f"track_{draw:04d}.npy", track)
        save_npy(out / "d0.npy", self.d0)
        if self.contacts is not None:
            save_npy(out / "contacts.npy", self.contacts)
        save_json(out / "summary.json", self.summary)


def simulate(model, draws=1, seed=0, device=None, fft=None, scan="brute",
             progress=False, keep_surfaces=False):
    """Simulate ``draws`` independent (slider, track) pairs of ``model``.

    Parameters
    ----------
    model : clrough.model.Model or clrough.surface.WhiteNoise
    draws : int
        Number of independent draws, >= 1.
    seed : int
        Seed of every surface: draw k uses (seed, k).
    device : clrough.device.Device or str, optional
        A device or its spec (see :func:`clrough.device.find_device`).
    fft, scan : str, optional
        FFT backend and scan method names.
    progress : bool
        Show a progress bar over draws.
    keep_surfaces : bool
        Keep each draw's (slider, track) heights (host float32) in ``Run.surfaces``.
    """
    if not (isinstance(draws, (int, np.integer)) and draws >= 1):
        raise ParameterError("draws", "an integer >= 1", draws)
    device = device if isinstance(device, Device) else Device(device)
    grid = model.grid
    generator = SurfaceGenerator(device, model, fft)
    scanner = Scanner(device, scan)
    plan = make_plan(grid, draws, generator.fft_name, device.info["compute_units"])
    check_fits(plan, device)
    rq_star = np.sqrt(2.0) * (1.0 if isinstance(model, WhiteNoise) else model.psd.Rq)

    d0 = np.empty((draws, grid.positions), np.float32)
    contacts = np.empty((draws, grid.positions, 2), np.int32)
    surfaces, timings = [], {"generate_s": 0.0, "scan_s": 0.0}
    start = time.perf_counter()
    for draw in tqdm(range(draws), desc="draws", unit="draw", disable=not progress):
        t0 = time.perf_counter()
        slider, track = generator.slider(seed, draw), generator.track(seed, draw)
        device.queue.finish()
        t1 = time.perf_counter()
        d0_draw, contacts[draw] = scanner(track, slider, contacts=True)
        d0[draw] = d0_draw / np.float32(rq_star)
        timings["generate_s"] += t1 - t0
        timings["scan_s"] += time.perf_counter() - t1
        if keep_surfaces:
            surfaces.append((slider.get(), track.get()))
    timings["total_s"] = time.perf_counter() - start
    summary = _summary(model, draws, seed, d0, device, generator.fft_name, scanner, plan,
                       timings)
    return Run(d0=d0, summary=summary, surfaces=surfaces, contacts=contacts)


def _params(model, draws, seed):
    if isinstance(model, WhiteNoise):
        return {"model": "white", "Ls": int(model.Ls), "track_factor": model.track_factor,
                "seed": seed, "draws": draws}
    psd = model.psd
    return {"model": "psd", "alpha": psd.alpha, "b": psd.b, "L_tilde": model.L_tilde,
            "track_factor": model.track_factor, "seed": seed, "draws": draws, "kL": psd.kL,
            "S0": psd.S0, "kl": psd.kl, "ks": psd.ks, "L": model.L, "Rq": psd.Rq,
            "lambda0": psd.lambda0}


def _summary(model, draws, seed, d0, device, fft_name, scanner, plan, timings):
    grid = model.grid
    lambda0 = 1.0 if isinstance(model, WhiteNoise) else model.psd.lambda0
    stats = moments(d0)
    per_draw = [dict(zip(stats["per_draw"], values))
                for values in zip(*stats["per_draw"].values())]
    return {
        "schema_version": SCHEMA_VERSION,
        "version": __version__,
        "params": _params(model, draws, seed),
        "grid": {"slider_shape": list(grid.slider_shape), "track_shape": list(grid.track_shape),
                 "dx": grid.dx, "positions": grid.positions, "dU": grid.dx / lambda0},
        "N": float(model.N),
        "delta_z": None if isinstance(model, WhiteNoise) else float(model.psd.delta_z),
        "per_draw": per_draw,
        **{k: stats[k] for k in ("mean", "std", "skew")},
        "device": device.info,
        "fft_backend": fft_name,
        "scan_method": scanner.method,
        "scan_pairs": int(scanner.pairs_evaluated),
        "scan_pairs_fraction": scanner.pairs_evaluated / scanner.brute_pairs_total,
        "memory_plan": plan.as_dict(),
        "timings": timings,
    }

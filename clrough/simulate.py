"""One run: several draws of (slider, track), their d0 traces, and the run's summary.

A run folder, written whole by :meth:`Run.write` and read by :meth:`clrough.case.Case.read`:

- ``d0.npy``: float32 d0_tilde = d0 / (sqrt(2) Rq), shape (draws, positions);
- ``contacts.npy``: int32 slider indices (i, j) of the contact point, (draws, positions, 2);
- ``summary.json``: parameters, grid, statistics, device, FFT backend, scan method and the
  pairs it evaluated, memory plan, timings;
- ``slider_XXXX.npy``, ``track_XXXX.npy`` with ``--save-surfaces``;
- ``manifest.json``: the SHA-256 of each of those files.
"""

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from . import __version__
from .analysis import moments
from .case import Case
from .device import Device
from .errors import ParameterError
from .io import MANIFEST, write_folder
from .plan import Outputs, make_plan
from .scan import ScanResult, SlabMax, Work, make_scanner
from .surface import SLIDER, TRACK, SlabBuffers, SurfaceGenerator

SCHEMA_VERSION = 1


@dataclass
class Run:
    """The d0_tilde traces (float32, (draws, positions)) and the summary of a run."""

    d0: np.ndarray
    summary: dict
    surfaces: list = field(default_factory=list)
    contacts: np.ndarray = None  # int32 (draws, positions, 2): slider indices (i, j) of d0

    @property
    def case(self):
        """The run as a :class:`clrough.case.Case`: what ``Case.read`` gives of its folder."""
        return Case(d0=self.d0, summary=self.summary, contacts=self.contacts)

    def write(self, out, overwrite=False):
        """Write the run folder ``out`` whole (``clrough.io.write_folder``): ``d0.npy``,
        ``contacts.npy``, surfaces if kept, ``summary.json`` and their ``manifest.json``.

        An existing ``out`` is replaced only as :func:`check_run_folder` allows.
        """
        check_run_folder(out, self.summary["params"], overwrite)
        files = {"d0.npy": self.d0, "summary.json": self.summary}
        if self.contacts is not None:
            files["contacts.npy"] = self.contacts
        for draw, (slider, track) in enumerate(self.surfaces):
            files[f"slider_{draw:04d}.npy"], files[f"track_{draw:04d}.npy"] = slider, track
        write_folder(out, files)


def check_run_folder(out, params, overwrite=False):
    """Refuse (ParameterError) to write a run of ``params`` to ``out`` where that would lose
    data: ``out`` must be new, empty, or a run folder of the same parameters (of any, with
    ``overwrite``). Call it before computing, so a refusal costs nothing."""
    out = Path(out)
    if str(out).strip() in ("", "."):
        raise ParameterError("--out", "a folder path other than the current folder", str(out))
    if not out.exists():
        return
    if not out.is_dir():
        raise ParameterError("--out", "a folder (this is a file)", str(out))
    if not any(out.iterdir()):
        return
    try:
        old = json.loads((out / "summary.json").read_text())["params"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        if (out / MANIFEST).exists():
            old = None  # a damaged run folder: replace it only when asked to
        else:
            raise ParameterError("--out", "a new or empty folder, or a run folder (this one "
                                 "holds other files)", str(out)) from exc
    if old != json.loads(json.dumps(params)) and not overwrite:
        raise ParameterError("--out", "a new folder, or a run of the same parameters (this "
                             "one holds another run: --overwrite replaces it)", str(out))


class Simulation:
    """A planned run: device, generator, scanner and memory plan, ready to simulate draws.

    Building it checks every parameter and the memory plan (``clrough.plan``), and refuses a
    case that cannot fit before anything large is allocated.

    Parameters
    ----------
    model : clrough.model.SurfaceModel
        :class:`~clrough.model.Model` or :class:`~clrough.model.WhiteNoise`.
    draws : int
        Number of independent draws, >= 1.
    device : clrough.device.Device or str, optional
        A device or its spec (see :func:`clrough.device.find_device`).
    fft, scan : str, optional
        FFT backend and scan method names (default: per device type, and ``pruned``).
    max_memory : float, optional
        Memory budget in bytes (default: 80 % of what is available).
    keep_surfaces : bool
        Keep each draw's (slider, track) heights (host float32) in ``Run.surfaces``.
    """

    def __init__(self, model, draws=1, device=None, fft=None, scan="pruned", max_memory=None,
                 keep_surfaces=False):
        if not (isinstance(draws, (int, np.integer)) and draws >= 1):
            raise ParameterError("draws", "an integer >= 1", draws)
        self.model, self.draws, self.keep_surfaces = model, int(draws), keep_surfaces
        self.device = device if isinstance(device, Device) else Device(device)
        self.generator = SurfaceGenerator(self.device, model, fft)
        self.scanner = make_scanner(self.device, scan)
        self.slab_buffers = SlabBuffers(self.device, self.generator.streamed)
        self.plan = make_plan(
            model.grid, self.generator,
            [self.slab_buffers, self.scanner, Outputs(self.draws, keep_surfaces)], self.device,
            max_memory)

    def params(self, seed):
        """The ``params`` that a run of ``seed`` records in ``summary.json``."""
        return self.model.params(self.draws, seed)

    def run(self, seed=0, progress=False):
        """Simulate the draws 0 .. draws - 1 of ``seed``; a :class:`Run`."""
        grid = self.model.grid
        d0 = np.empty((self.draws, grid.positions), np.float32)
        contacts = np.empty((self.draws, grid.positions, 2), np.int32)
        surfaces, timings = [], {"generate_s": 0.0, "scan_s": 0.0}
        work = Work()
        start = time.perf_counter()
        for draw in tqdm(range(self.draws), desc="draws", unit="draw", disable=not progress):
            result, kept = self.draw(seed, draw, timings)
            d0[draw], contacts[draw], work = result.d0, result.contacts, work + result.work
            if kept:
                surfaces.append(kept)
        timings["total_s"] = time.perf_counter() - start
        summary = _summary(self.model, self.draws, seed, d0, self.device,
                           self.generator.fft_name, self.scanner.method, work, self.plan,
                           timings)
        return Run(d0=d0, summary=summary, surfaces=surfaces, contacts=contacts)

    def draw(self, seed: int, draw: int, timings: dict) -> tuple[ScanResult, tuple | None]:
        """One draw, generated and scanned slab by slab: its scan result (d0_tilde float32,
        contacts int32 (positions, 2), work) and, if kept, its (slider, track) heights; adds
        its times to ``timings``."""
        grid, gen, queue = self.model.grid, self.generator, self.device.queue
        t0 = time.perf_counter()
        slider = gen.stream(grid.slider_shape, seed, draw, SLIDER, reuse=True)
        track = gen.stream(grid.track_shape, seed, draw, TRACK, reuse=True)
        timings["generate_s"] += time.perf_counter() - t0
        slabs = SlabMax(self.scanner, grid.positions)
        buffers = self.slab_buffers.arrays(grid, self.plan.slab_rows)
        kept = []
        for y0, y1 in self.plan.slabs:
            t0 = time.perf_counter()
            slider_rows, track_rows = (
                stream.rows(y0, y1, out=None if slab is None else slab[:y1 - y0])
                for stream, slab in zip((slider, track), buffers))
            queue.finish()
            t1 = time.perf_counter()
            slabs.add(track_rows, slider_rows, y0)
            timings["generate_s"] += t1 - t0
            timings["scan_s"] += time.perf_counter() - t1
            if self.keep_surfaces:
                kept.append((slider_rows.get(), track_rows.get()))
        rq_star = np.float32(np.sqrt(2.0) * self.model.Rq)
        surfaces = tuple(np.concatenate(part) for part in zip(*kept)) if kept else None
        return ScanResult(slabs.d0 / rq_star, slabs.contacts, slabs.work), surfaces


def simulate(model, draws=1, seed=0, device=None, fft=None, scan="pruned", progress=False,
             keep_surfaces=False, max_memory=None):
    """Simulate ``draws`` independent (slider, track) pairs of ``model``: a :class:`Run`.

    Draw k uses the surfaces (seed, k). See :class:`Simulation` for the other parameters.
    """
    return Simulation(model, draws, device, fft, scan, max_memory, keep_surfaces).run(
        seed, progress)


def _summary(model, draws, seed, d0, device, fft_name, scan_method, work, plan, timings):
    stats = moments(d0)
    per_draw = [dict(zip(stats["per_draw"], values))
                for values in zip(*stats["per_draw"].values())]
    return {
        "schema_version": SCHEMA_VERSION,
        "version": __version__,
        "params": model.params(draws, seed),
        "grid": model.grid_record(),
        "N": float(model.N),
        "delta_z": model.delta_z,
        "per_draw": per_draw,
        **{k: stats[k] for k in ("mean", "std", "skew")},
        "device": device.info,
        "fft_backend": fft_name,
        "scan_method": scan_method,
        "scan_pairs": work.exact_pairs,
        "scan_pairs_fraction": work.fraction,
        "memory_plan": plan.as_dict(),
        "timings": timings,
    }

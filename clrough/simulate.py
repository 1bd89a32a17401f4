"""One run: several draws of (slider, track), their d0 traces, and the run's summary.

A run folder, written whole by :meth:`Run.write` and read by :meth:`clrough.case.Case.read`:

- ``d0.npy``: float32 d0_tilde = d0 / (sqrt(2) Rq), shape (draws, positions);
- ``contacts.npy``: int32 slider indices (i, j) of the contact point, (draws, positions, 2);
- with a slider free to tilt (``slider_dof = "tilt"``, see :mod:`clrough.scan.tilt`):
  ``d_tilt.npy`` (float32 (draws, positions): the load point's rest height over Rq*),
  ``tilt_angles.npy`` (float32 (draws, positions, 2): the slopes along x and y in units of
  Rq*/lambda0; times ``tilt.rq_star_over_lambda0`` of the summary they are radians),
  ``supports.npy`` (int32 (draws, positions, 3, 2): slider indices (i, j) of the supporting
  points, -1 past their count) and ``support_count.npy`` (int8 (draws, positions): 1 to 3);
- ``summary.json``: parameters, grid, statistics, device, FFT backend, scan method and the
  pairs it evaluated, memory plan, timings;
- ``slider_XXXX.npy``, ``track_XXXX.npy`` with ``--save-surfaces``;
- ``manifest.json``: the SHA-256 of each of those files.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyopencl.array as cl_array
from tqdm import tqdm

from .case import TILT_FILES, Case, tilt_outputs
from .device import Device
from .errors import ParameterError
from .io import check_replaceable, output_lock, read_json, write_folder
from .model import SurfaceModel
from .plan import Outputs, make_plan
from .scan import ScanResult, Work, make_scanner
from .scan_names import CENTRE
from .summary import Summary, footprint_record
from .surface import SLIDER, TRACK, SlabBuffers, make_source, split_seed
from .surface.form import FormApplier, SliderForm, check_apex, check_footprint, check_form
from .target import MIN_DRAWS, Decision, Target, draw_means, standard_error


@dataclass
class Run:
    """The d0_tilde traces (float32, (draws, positions)) and the summary of a run.

    ``tilt``: with a slider free to tilt, its arrays by file stem (``d_tilt``,
    ``tilt_angles``, ``supports``, ``support_count``; see the module docstring).
    """

    d0: np.ndarray
    summary: dict
    surfaces: list = field(default_factory=list)
    contacts: np.ndarray | None = None  # int32 (draws, positions, 2): slider (i, j) of d0
    tilt: dict[str, np.ndarray] | None = None

    @property
    def case(self) -> Case:
        """The run as a :class:`clrough.case.Case`: what ``Case.read`` gives of its folder."""
        return Case(d0=self.d0, summary=self.summary, contacts=self.contacts, tilt=self.tilt)

    def write(self, out: str | Path, overwrite: bool = False) -> None:
        """Write the run folder ``out`` whole (``clrough.io.write_folder``): ``d0.npy``,
        ``contacts.npy``, the tilt arrays, surfaces if kept, ``summary.json`` and their
        ``manifest.json``, holding the folder's lock (``clrough.io.output_lock``).

        An existing ``out`` is replaced only as :func:`check_run_folder` allows.
        """
        files = {"d0.npy": self.d0, "summary.json": self.summary}
        if self.contacts is not None:
            files["contacts.npy"] = self.contacts
        for name, array in (self.tilt or {}).items():
            files[f"{name}.npy"] = array
        for draw, (slider, track) in enumerate(self.surfaces):
            files[f"slider_{draw:04d}.npy"], files[f"track_{draw:04d}.npy"] = slider, track
        with output_lock(out):
            check_run_folder(out, self.summary["params"], overwrite)
            write_folder(out, files)


def check_run_folder(out, params, overwrite=False, needed_bytes=0):
    """Refuse (ParameterError naming ``out``) to write a run of ``params`` to ``out`` where
    that would lose data or cannot be done: ``out`` must be a folder clrough may replace
    (:func:`clrough.io.check_replaceable`: new, empty, or written by clrough and unchanged,
    whatever ``overwrite`` says; with ``needed_bytes`` free), and an existing run must be
    of the same parameters (of any, with ``overwrite``; ``params`` None: the path alone is
    checked). Call it before computing, so a refusal costs nothing, and again under the
    folder's lock before writing."""
    out = check_replaceable(out, "out", needed_bytes)
    if not out.exists() or not any(out.iterdir()):
        return
    try:
        old = read_json(out / "summary.json")["params"]
    except (OSError, ValueError, KeyError, TypeError):
        old = None  # a run folder whose summary is not a run's: replace it only when asked
    if params is not None and old != json.loads(json.dumps(params)) and not overwrite:
        raise ParameterError(
            "out",
            "a new folder, or a run of the same parameters (this "
            "one holds another run: {overwrite} replaces it)",
            str(out),
        )


class Simulation:
    """A planned run: device, generator, scanner and memory plan, ready to simulate draws.

    Building it checks every parameter and the memory plan (``clrough.plan``), and refuses a
    case that cannot fit before anything large is allocated.

    Parameters
    ----------
    model : clrough.model.SurfaceModel
        :class:`~clrough.model.Model` or :class:`~clrough.model.WhiteNoise`.
    draws : int
        Number of independent draws, >= 1 (with ``target``: ignored, its cap is the most).
    device : clrough.device.Device or str, optional
        A device or its spec (see :func:`clrough.device.find_device`).
    fft, scan : str, optional
        FFT backend and scan method names (default: per device type, and ``pruned``).
    max_memory : float, optional
        Memory budget in bytes (default: 80 % of what is available).
    keep_surfaces : bool
        Keep each draw's (slider, track) heights (host float32) in ``Run.surfaces``.
    slider_dof : {"fixed", "tilt"}
        The paper's slider (translation along z only), or one also free to tilt
        (:mod:`clrough.scan.tilt`; the whole slider is scanned in one slab).
    load_point : (float, float)
        With ``tilt``: the load point as fractions of the slider's extent along (x, y).
    target : clrough.target.Target, optional
        Draw until the standard error of the mean of d0_tilde reaches it, or its cap (the
        memory plan is made for the cap).
    slider_form : clrough.surface.form.SliderForm, optional
        The slider's form (default: flat, the paper's; ``docs/curved.md``), added to each
        slab's slider rows on the device before the scan. Not with ``slider_dof = "tilt"``.
    footprint : {"warn", "refuse"}
        With a curved form, what a run does when its slider's edge could have held the
        contact (:func:`clrough.summary.footprint_record`): a warning, or a
        ParameterError naming L_tilde.
    """

    def __init__(
        self,
        model: SurfaceModel,
        draws: int = 1,
        device: Device | str | None = None,
        fft: str | None = None,
        scan: str = "pruned",
        max_memory: float | None = None,
        keep_surfaces: bool = False,
        slider_dof: str = "fixed",
        load_point: tuple[float, float] = CENTRE,
        target: Target | None = None,
        slider_form: SliderForm | None = None,
        footprint: str = "warn",
    ):
        self.target = target
        self.form = check_form(slider_form, slider_dof, footprint)
        self.footprint_policy = footprint
        draws = draws if target is None else target.max_draws
        if not (
            isinstance(draws, (int, np.integer)) and not isinstance(draws, bool) and draws >= 1
        ):
            raise ParameterError("draws", "an integer >= 1", draws)
        self.model, self.draws, self.keep_surfaces = model, int(draws), keep_surfaces
        self.device = device if isinstance(device, Device) else Device(device)
        self.tilt = slider_dof == "tilt"
        self.scanner = make_scanner(self.device, scan, slider_dof, load_point=load_point)
        self.generator = make_source(self.device, model, fft)
        self.slab_buffers = SlabBuffers(self.device, self.generator.streamed)
        self.outputs = Outputs(self.draws, keep_surfaces, self.tilt)
        self.smooth = bool(getattr(model, "smooth_slider", False))
        grid = model.grid
        check_apex(self.form, grid.slider_shape, grid.dx / model.lambda0, 1.0)  # sag in Rq*
        self.applier = (
            None
            if self.form.flat
            else FormApplier(
                self.device, self.form, grid.slider_shape, model.rq_star, grid.dx / model.lambda0
            )
        )
        parts = [self.slab_buffers, self.scanner, self.outputs]
        self.plan = make_plan(
            model.grid,
            self.generator,
            parts + ([self.applier] if self.applier else []),
            self.device,
            max_memory,
            whole=self.tilt,
            size=(model.size_name, getattr(model, model.size_name, None)),
        )

    @property
    def output_bytes(self) -> int:
        """Bytes of the run folder that :meth:`Run.write` writes (a bound)."""
        return self.outputs.file_bytes(self.model.grid)

    def params(self, seed: int, draws: int | None = None) -> dict:
        """The ``params`` that a run of ``seed`` and ``draws`` draws (default: all)
        records in ``summary.json`` (a ParameterError if ``seed`` is not an integer in
        [0, 2**64)); with a target, also its record (:meth:`clrough.target.Target.as_dict`)."""
        split_seed(seed)
        params = self.model.params(self.draws if draws is None else draws, seed)
        if self.target is not None:
            params["target"] = self.target.as_dict()
        if self.tilt:
            params.update(slider_dof="tilt", load_point=list(self.scanner.load_point))
        params.update(self.form.params())
        if self.form.kind == "table":
            grid = self.model.grid
            params["slider_form_sha256"] = self.form.digest(
                grid.slider_shape, grid.dx / self.model.lambda0, self.model.rq_star
            )
        return params

    def run(self, seed: int = 0, progress: bool = False, batch: int = MIN_DRAWS) -> Run:
        """Simulate the draws 0, 1, ... of ``seed``: all ``draws`` of them, or with a
        target those up to where its rule stops (:meth:`clrough.target.Target.decide`,
        tested after every ``batch`` draws: the same draws whatever ``batch``); a
        :class:`Run`. ``progress``: a bar on stderr (a terminal only), with the current
        standard error of the mean (Rq*) under a target."""
        split_seed(seed)  # a bad seed is refused before any work
        if not (isinstance(batch, int) and not isinstance(batch, bool) and batch >= 1):
            raise ParameterError("batch", "an integer >= 1", batch)
        grid = self.model.grid
        d0 = np.empty((self.draws, grid.positions), np.float32)
        contacts = np.empty((self.draws, grid.positions, 2), np.int32)
        tilt = _tilt_arrays(self.draws, grid.positions) if self.tilt else None
        surfaces, timings, works, ranges = [], {"generate_s": 0.0, "scan_s": 0.0}, [], []
        start, done, decision = time.perf_counter(), 0, None
        bar = tqdm(total=self.draws, desc="draws", unit="draw", disable=None if progress else True)
        while done < self.draws and decision is None:
            for draw in range(done, min(done + batch, self.draws)):
                result, kept = self.draw(seed, draw, timings, ranges)
                d0[draw], contacts[draw] = result.d0, result.contacts
                works.append(result.work)
                for name, values in tilt_outputs(result).items() if tilt else ():
                    tilt[name][draw] = values
                surfaces += [kept] if kept else []
                done = draw + 1
                bar.update()
            decision = self._decide(d0[:done], bar)
        bar.close()
        n = decision.draws if decision else done  # draws past a target's stop are dropped
        tilt = None if tilt is None else {k: v[:n] for k, v in tilt.items()}
        timings["total_s"] = time.perf_counter() - start
        footprint = None if self.applier is None else self._footprint(d0[:n], ranges[:n])
        summary = _summary(self, seed, d0[:n], tilt, sum(works[:n], Work()), timings, footprint)
        return Run(
            d0=d0[:n], summary=summary, surfaces=surfaces[:n], contacts=contacts[:n], tilt=tilt
        )

    def _decide(self, d0: np.ndarray, bar: tqdm) -> Decision | None:
        """The target's stop among the draws ``d0`` so far (None: go on, or no target);
        their standard error on the progress ``bar``."""
        if self.target is None:
            return None
        means = draw_means(d0)
        bar.set_postfix_str(f"se {standard_error(means):.3g}")
        return self.target.decide(means)

    def _footprint(self, d0: np.ndarray, ranges: list) -> dict:
        """The run's footprint record (:func:`clrough.summary.footprint_record`) from its
        d0 (Rq*) and each draw's (highest track, lowest slider roughness) ``ranges`` (height
        units); warned of, or refused (``footprint = "refuse"``), naming L_tilde if not ok."""
        model, grid = self.model, self.model.grid
        edge = self.form.edge_sag(grid.slider_shape, grid.dx / model.lambda0)
        spans = [
            (top - bottom) / model.rq_star - float(trace.min())
            for (top, bottom), trace in zip(ranges, d0)
        ]
        return check_footprint(
            footprint_record(edge, spans),
            self.footprint_policy,
            model.size_name,
            getattr(model, model.size_name, None),
        )

    def draw(
        self, seed: int, draw: int, timings: dict, ranges: list | None = None
    ) -> tuple[ScanResult, tuple | None]:
        """One draw, generated and scanned slab by slab: its scan result in units of Rq*
        (d0_tilde float32, contacts int32 (positions, 2), work; tilted: also d_tilt and the
        slopes in Rq*/lambda0) and, if kept, its (slider, track) heights (the slider's with
        its form); adds its times to ``timings``; with a curved form, appends to ``ranges``
        the draw's (highest track, lowest slider roughness) height in height units."""
        grid, gen, queue = self.model.grid, self.generator, self.device.queue
        t0 = time.perf_counter()
        slider = (
            None if self.smooth else gen.stream(grid.slider_shape, seed, draw, SLIDER, reuse=True)
        )
        track = gen.stream(grid.track_shape, seed, draw, TRACK, reuse=True)
        timings["generate_s"] += time.perf_counter() - t0
        slabs = self.scanner.slabs(grid.positions)
        buffers = self.slab_buffers.arrays(grid, self.plan.slab_rows)
        # kept heights go straight from each slab into the draw's host arrays: no copies
        kept = (
            tuple(np.empty(shape, np.float32) for shape in (grid.slider_shape, grid.track_shape))
            if self.keep_surfaces
            else None
        )
        extremes = [-np.inf, np.inf]
        for y0, y1 in self.plan.slabs:
            t0 = time.perf_counter()
            slider_rows, track_rows = (
                self._zeros(y1 - y0, slab)
                if stream is None
                else stream.rows(y0, y1, out=None if slab is None else slab[: y1 - y0])
                for stream, slab in zip((slider, track), buffers)
            )
            if self.applier is not None:
                extremes = [
                    max(extremes[0], cl_array.max(track_rows).get()),
                    min(extremes[1], cl_array.min(slider_rows).get()),
                ]
                self.applier(slider_rows, y0)
            queue.finish()
            t1 = time.perf_counter()
            slabs.add(track_rows, slider_rows, y0)
            timings["generate_s"] += t1 - t0
            timings["scan_s"] += time.perf_counter() - t1
            if kept is not None:
                for rows, host in zip((slider_rows, track_rows), kept):
                    rows.get(ary=host[y0:y1])
        if self.applier is not None and ranges is not None:
            ranges.append(extremes)
        rq_star = self.model.rq_star
        # slopes per grid step in units of Rq*/lambda0
        return slabs.result.in_units(rq_star, rq_star * grid.dx / self.model.lambda0), kept

    def _zeros(self, rows: int, slab: cl_array.Array | None) -> cl_array.Array:
        """A smooth slider's ``rows`` rows: zeros, in ``slab`` if given."""
        if slab is None:
            return cl_array.zeros(self.device.queue, (rows, self.model.grid.Ls), np.float32)
        part = slab[:rows]
        part.fill(0)
        return part


def simulate(
    model: SurfaceModel,
    draws: int = 1,
    seed: int = 0,
    device: Device | str | None = None,
    fft: str | None = None,
    scan: str = "pruned",
    progress: bool = False,
    keep_surfaces: bool = False,
    max_memory: float | None = None,
    slider_dof: str = "fixed",
    load_point: tuple[float, float] = CENTRE,
    target: Target | None = None,
    batch: int = MIN_DRAWS,
    slider_form: SliderForm | None = None,
    footprint: str = "warn",
) -> Run:
    """Simulate ``draws`` independent (slider, track) pairs of ``model`` (with ``target``:
    until it is reached, ``batch`` draws at a time): a :class:`Run`.

    Draw k uses the surfaces (seed, k). See :class:`Simulation` for the other parameters.
    """
    return Simulation(
        model,
        draws,
        device,
        fft,
        scan,
        max_memory,
        keep_surfaces,
        slider_dof,
        load_point,
        target,
        slider_form,
        footprint,
    ).run(seed, progress, batch)


def _tilt_arrays(draws: int, positions: int) -> dict[str, np.ndarray]:
    return {
        name: np.empty((draws, positions, *tail), dtype)
        for name, (tail, dtype) in TILT_FILES.items()
    }


def _summary(
    sim: Simulation,
    seed: int,
    d0: np.ndarray,
    tilt: dict | None,
    work: Work,
    timings: dict,
    footprint: dict | None = None,
) -> dict:
    model = sim.model
    slider = (
        None
        if getattr(model, "like_track", True)
        else {"Rq_star": model.rq_star, "lambda0": model.lambda0, "smooth": sim.smooth}
    )
    return Summary.of(
        d0,
        tilt=tilt,
        rq_star_over_lambda0=model.rq_star / model.lambda0,
        footprint=footprint,
        slider=slider,
        params=sim.params(seed, len(d0)),
        grid=model.grid_record(),
        N=float(model.N),
        delta_z=model.delta_z,
        device=sim.device.info,
        fft_backend=sim.generator.fft_name,
        scan_method=sim.scanner.method,
        scan_pairs=work.exact_pairs,
        scan_pairs_fraction=work.fraction,
        memory_plan=sim.plan.as_dict(),
        timings=timings,
        heights=None if model.marginal is None else model.marginal.record(),
        target=None if sim.target is None else sim.target.record(draw_means(d0)),
    ).to_json()

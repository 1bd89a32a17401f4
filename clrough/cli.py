"""Command line: a thin shell over the Python API. Bad input exits with code 2 and one line.

Messages go to stderr through :mod:`logging` (one logger per module): warnings and errors by
default, ``-v`` adds info, ``-vv`` debug, ``-q`` leaves errors only (and no progress bars).
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from . import __version__
from .errors import ParameterError

log = logging.getLogger(__name__)


def _devices(args):
    from .device import all_devices, describe, find_device
    for index, device in enumerate(all_devices()):
        info = describe(device)
        print(f"{index}: {info['platform']}: {info['name']} [{info['type']}] "
              f"{info['compute_units']} compute units, "
              f"{info['global_mem_bytes'] / 2**30:.1f} GiB global, "
              f"{info['max_alloc_bytes'] / 2**30:.1f} GiB max buffer")
    try:
        find_device()  # logs (-v) which device a command without --device gets, and why
    except ParameterError as exc:
        log.warning("%s", exc)


def _model(args):
    from .model import Model
    from .model import WhiteNoise
    psd_only = {"--alpha": args.alpha, "--b": args.b, "--L": args.L,
                "--kL-factor": args.kL_factor}
    if args.model == "white":
        if args.Ls is None:
            raise ParameterError("--Ls", "given with --model white (slider side in points)")
        given = [name for name, value in psd_only.items() if value is not None]
        if given:
            raise ParameterError(given[0], "given only with --model psd (white noise has "
                                 "no spectrum: its size is --Ls)")
        return WhiteNoise(args.Ls)
    if args.Ls is not None:
        raise ParameterError("--Ls", "given only with --model white (the PSD model's size "
                             "is --L)")
    missing = [f"--{name}" for name in ("alpha", "b", "L") if getattr(args, name) is None]
    if missing:
        raise ParameterError(missing[0], "given with --model psd (with --alpha, --b, --L)")
    kL_factor = 1.0 if args.kL_factor is None else args.kL_factor
    return Model.from_dimensionless(args.alpha, args.b, args.L, kL_factor=kL_factor)


def _numbers(count: int, form: str) -> Callable[[str], tuple[float, ...]]:
    """An argparse type: ``count`` comma-separated numbers, ``form`` naming them."""
    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            values = ()
        if len(values) != count:
            raise argparse.ArgumentTypeError(f"{text!r}: {form}")
        return values
    return parse


_case = _numbers(3, "three numbers ALPHA,B,L_TILDE")  # (alpha, b, L_tilde)
_load_point = _numbers(2, "two numbers X,Y in [0, 1]")  # fractions of the slider side


def parse_memory(text: str) -> float:
    """Bytes from '12G', '800M', '2.5GiB' or a plain number of bytes."""
    units = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
    t = text.strip().upper().removesuffix("IB").removesuffix("B")
    unit = t[-1] if t and t[-1] in units else ""
    try:
        value = float(t[:-1] if unit else t) * units[unit]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: a size such as 12G or 800M") from None
    if not (math.isfinite(value) and value > 0):  # nan, inf, 1e400
        raise argparse.ArgumentTypeError(f"{text!r}: must be a finite size > 0")
    return value


def _simulate(args):
    from .io import output_lock
    from .scan.tilt import CENTRE
    from .simulate import Simulation, check_run_folder
    if args.out is None and not args.dry_run:
        raise ParameterError("--out", "given (the output folder), unless --dry-run")
    if args.load_point is not None and args.slider_dof != "tilt":
        raise ParameterError("--load-point", "given only with --slider-dof tilt",
                             ",".join(f"{v:g}" for v in args.load_point))
    if args.out is not None:  # a path that cannot take the run: refused before any work
        check_run_folder(args.out, None)
    sim = Simulation(_model(args), draws=args.draws, device=args.device, fft=args.fft,
                     scan=args.scan, max_memory=args.max_memory,
                     keep_surfaces=args.save_surfaces, slider_dof=args.slider_dof,
                     load_point=args.load_point or CENTRE)
    if args.dry_run:
        print(sim.plan.describe(sim.model.grid))
        print(f"device {sim.device.info['name']}, fft {sim.generator.fft_name}, "
              f"scan {sim.scanner.method}; nothing computed or written")
        return
    with output_lock(args.out):  # one writer of args.out from the check to the rename
        check_run_folder(args.out, sim.params(args.seed), args.overwrite,  # before any work
                         needed_bytes=sim.output_bytes)
        run = sim.run(seed=args.seed, progress=not args.quiet)
        run.write(args.out, overwrite=args.overwrite)
    if not args.quiet:
        s = run.summary
        print(f"{args.out}: {s['params']['draws']} draws, N = {s['N']:.6g}, "
              f"mean {s['mean']['value']:.4f} std {s['std']['value']:.4f} "
              f"skew {s['skew']['value']:.4f} (d0 / Rq*); device {s['device']['name']}, "
              f"fft {s['fft_backend']}, scan {s['scan_method']}, "
              f"{s['timings']['total_s']:.2f} s")
        if "tilt" in s:
            t = s["tilt"]
            print(f"tilted slider: mean {t['mean']['value']:.4f} std {t['std']['value']:.4f} "
                  f"skew {t['skew']['value']:.4f} (d_tilt / Rq*); resting on 1, 2, 3 points: "
                  + ", ".join(f"{100 * f:.1f} %" for f in t["support_fractions"].values()))


def _scan_measured(args):
    from .io import output_lock
    from .scan.tilt import CENTRE
    from .measured import scan_measured
    from .simulate import check_run_folder
    from .topography import parse_region
    if args.load_point is not None and args.slider_dof != "tilt":
        raise ParameterError("--load-point", "given only with --slider-dof tilt",
                             ",".join(f"{v:g}" for v in args.load_point))
    check_run_folder(args.out, None)  # a path that cannot take the run: before the lock
    with output_lock(args.out):
        run = scan_measured(
            args.track, args.slider, out=args.out, overwrite=args.overwrite,
            device=args.device, method=args.scan, slider_dof=args.slider_dof,
            load_point=args.load_point or CENTRE, window=args.window, rq_star=args.rq_star,
            keep_surfaces=args.save_surfaces, dx=args.dx, unit=args.unit,
            direction=args.direction, slider_face=args.slider_face,
            level_method=args.level,
            track_region=parse_region(args.track_region, "--track-region"),
            slider_region=parse_region(args.slider_region, "--slider-region"),
            resample_method=args.resample, step=args.step)
    if not args.quiet:
        s, m = run.summary, run.summary["measured"]
        print(f"{args.out}: {s['grid']['positions']} positions, N = {s['N']:.6g}, "
              f"delta_z {s['delta_z']:.4f}, Rq* {m['Rq_star']:.4g} {m['unit']}, lambda0 "
              f"{m['lambda0']:.4g} {m['unit']}; mean {s['mean']['value']:.4f} std "
              f"{s['std']['value']:.4f} skew {s['skew']['value']:.4f} (d0 / Rq*)")


def _evt(args):
    from .evt import format_table, predictions
    from .model import Model
    delta = args.delta
    if (args.alpha is None) != (args.b is None):
        raise ParameterError("--alpha" if args.alpha is None else "--b",
                             "given together with --b / --alpha (to compute delta_z)")
    if args.alpha is not None:
        if args.L is None:
            raise ParameterError("--L", "given with --alpha and --b (delta_z depends on "
                                 "L_tilde through kL = 1/L)")
        if delta is not None:
            raise ParameterError("--delta", "given only without --alpha and --b (they set "
                                 "delta = delta_z)", delta)
        delta = Model.from_dimensionless(args.alpha, args.b, args.L).psd.delta_z
    print(format_table(predictions(N=args.N, delta=delta, L_tilde=args.L)))


def _analyze(args):
    from .results import analyze_run, comparison_table
    result = analyze_run(args.dir, args.case)
    spectral = result["spectral"]
    print(comparison_table(result))
    print("spectral: " + ", ".join(f"{k} {v['value']:.4g} +- {v['spread']:.2g}"
                                   for k, v in spectral.items()))
    if result["laws"]:
        print("paper's laws: " + ", ".join(f"{k} {v:.4g}" for k, v in result["laws"].items()))
    print(f"wrote {result['written_to']}")


def _sweep(args):
    from .campaign import load_campaign, sweep
    from .store import CLAIM_LEASE_S
    campaign = load_campaign(args.campaign)
    for alpha, b, L, reason in campaign.skipped:
        log.warning("skipped alpha=%g b=%g L_tilde=%g: %s", alpha, b, L, reason)
    report = sweep(campaign, args.out, scheduler=args.scheduler, workers=args.workers,
                   device=args.device, progress=not args.quiet)
    print(f"{args.out}: {report.total} draws of {len(campaign.cases)} cases: "
          f"{report.skipped_done} already stored, {report.computed} computed "
          f"({len(report.recomputed)} recomputed), {report.claimed} left to another sweep, "
          f"{len(report.failures)} failed; {report.seconds:.1f} s")
    if report.claimed:
        log.warning("%d draws left to another sweep computing them: run `clrough collect %s` "
                    "when it ends (a killed sweep's claims lapse %d s after it stopped: "
                    "sweep again then)", report.claimed, args.out, CLAIM_LEASE_S)
    causes = {}  # one line per cause, not per draw
    for task, cause in report.failures:
        causes.setdefault(cause, []).append(task)
    for cause, tasks in causes.items():
        log.error("failed: %d draw(s), the first %s: %s", len(tasks), tasks[0], cause)
    return 1 if report.failures else 0


def _export(args):
    from .export import export
    print(f"wrote {export(args.dir, args.out, args.case)}")


def _collect(args):
    from .results import collect
    print(f"wrote {collect(args.dir)}")


def _figures(args):
    from .device import Device
    from .figures import make_figures
    from .figures.save import check_formats
    from .io import WriteError, check_replaceable, new_folder, output_lock
    from .report import write_report
    from .results import load_cases, store_case
    formats = check_formats([f.strip() for f in args.format.split(",") if f.strip()])
    out = check_replaceable(args.out)  # all refusals before the first figure is drawn
    # Fig. 3's topographies: a device asked for is probed now; none asked, none is needed
    device = None if args.device is None else Device(args.device)
    cases = [store_case(args.dir, args.case)] if args.case else load_cases(args.dir)
    with output_lock(out):  # the whole set or none: drawn aside, swapped in at the end
        check_replaceable(out)
        try:
            with new_folder(out) as tmp:
                results = make_figures(cases, tmp, formats=formats, device=device,
                                       progress=not args.quiet)
                write_report(cases, results, tmp)
        except OSError as exc:
            raise WriteError(out, exc) from exc
    for name, result in results.items():
        if isinstance(result, dict):
            log.warning("%s: not drawn: %s", name, result["missing"])
    print(f"wrote {out / 'report.html'}")


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends ``(default: X)`` to an option's help, unless the help already states its
    default or it has none (None, or False for a flag)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.default is None or action.default is False or "default" in text:
            return text
        return super()._get_help_string(action)


def _verbosity_options() -> argparse.ArgumentParser:
    """``-v`` and ``-q``, accepted before the command and after it."""
    common = argparse.ArgumentParser(add_help=False)
    group = common.add_mutually_exclusive_group()
    group.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                       help="more messages on stderr: -v info, -vv debug (default: warnings "
                       "and errors)")
    group.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                       help="errors only: no warnings, no progress bars, no summary line "
                       "from simulate")
    return common


def parser() -> argparse.ArgumentParser:
    """The ``clrough`` argument parser."""
    common = _verbosity_options()
    p = argparse.ArgumentParser(
        prog="clrough", parents=[common], formatter_class=_HelpFormatter,
        description="The normal motion of a rough slider sliding on a rough track, simulated "
        "on any OpenCL device, with its extreme-value theory. Bad input exits with code 2 and "
        "one line naming the parameter.",
        epilog="The device of a command without --device: $CLROUGH_DEVICE (as --device), else "
        "$PYOPENCL_CTX (PLATFORM[:DEVICE], pyopencl's syntax), else a GPU, else the first "
        "device. `clrough COMMAND --help` for each command's options.")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def command(name: str, text: str,
                *parents: argparse.ArgumentParser) -> argparse.ArgumentParser:
        return sub.add_parser(name, help=text, description=text, parents=[common, *parents],
                              formatter_class=_HelpFormatter)

    command("devices", "list OpenCL platforms and devices").set_defaults(run=_devices)
    for add in (_add_simulate, _add_scan, _add_evt, _add_readers, _add_sweep):
        add(command)
    return p


Command = Callable[..., argparse.ArgumentParser]


def _run_options() -> argparse.ArgumentParser:
    """The options ``simulate`` and ``scan`` share: how the run is scanned and written."""
    from .scan import METHODS, SLIDER_DOFS
    r = argparse.ArgumentParser(add_help=False)
    r.add_argument("--overwrite", action="store_true",
                   help="replace a run folder of other parameters or inputs given as --out")
    r.add_argument("--device", help="index or name substring, see `clrough devices` (default: "
                   "$CLROUGH_DEVICE, else $PYOPENCL_CTX as PLATFORM[:DEVICE], else a GPU, "
                   "else the first device)")
    r.add_argument("--scan", default="pruned", metavar="{" + ",".join(METHODS) + "}",
                   help="scan method; all exact and identical")
    r.add_argument("--slider-dof", default="fixed", metavar="{" + ",".join(SLIDER_DOFS) + "}",
                   help="fixed: the paper's slider (z only); tilt: also free to tilt, resting "
                        "on 1-3 points (writes d_tilt.npy, tilt_angles.npy, supports.npy, "
                        "support_count.npy)")
    r.add_argument("--load-point", type=_load_point, metavar="X,Y",
                   help="with --slider-dof tilt: the load point, fractions of the slider side "
                        "from its corner (i, j) = (0, 0) (default: its centre, 0.5,0.5)")
    r.add_argument("--save-surfaces", action="store_true",
                   help="also write each draw's slider and track heights (slider_XXXX.npy, "
                   "track_XXXX.npy)")
    return r


def _add_simulate(command: Command) -> None:
    from .fft import BACKENDS
    s = command("simulate", "simulate draws of a case; write d0.npy, summary.json",
                _run_options())
    s.add_argument("--model", choices=("psd", "white"), default="psd",
                   help="the paper's PSD or uncorrelated Gaussian heights")
    s.add_argument("--alpha", type=float, help="PSD slope alpha, > 2 (required with --model psd)")
    s.add_argument("--b", type=float, help="kl/ks, in (0, 1] (required with --model psd)")
    s.add_argument("--L", "--L-tilde", "--L_tilde", dest="L", type=float,
                   help="slider side L_tilde = L/lambda0 (required with --model psd)")
    s.add_argument("--kL-factor", type=float,
                   help="lowest wavenumber kL = factor/L (cycles per length) (default: 1)")
    s.add_argument("--Ls", type=int, help="slider side in points (required with --model white)")
    s.add_argument("--draws", type=int, default=15, help="independent draws")
    s.add_argument("--seed", type=int, default=0, help="seed of the surfaces")
    s.add_argument("--out", help="output folder (required unless --dry-run): new, empty, or "
                   "a run folder clrough wrote, unchanged, of the same parameters (of any, "
                   "with --overwrite), which it replaces whole")
    s.add_argument("--fft", metavar="{" + ",".join(BACKENDS) + "}",
                   help="FFT backend (default: vkfft on a GPU if installed, else scipy)")
    s.add_argument("--max-memory", type=parse_memory,
                   help="memory budget, e.g. 12G (default: 80%% of the memory available)")
    s.add_argument("--dry-run", action="store_true",
                   help="print the plan (grid, slabs, estimated peak memory) and exit")
    s.set_defaults(run=_simulate)


def _add_scan(command: Command) -> None:
    m = command("scan", "the sliding separation of given surfaces (files: .npy, .npz, .txt, "
                ".xyz, or any SurfaceTopography reads); write d0.npy, summary.json",
                _run_options())
    m.add_argument("--track", required=True, help="the track's topography file (required)")
    m.add_argument("--slider", required=True, help="the slider's topography file (required; "
                   "may be the track's file, with --track-region and --slider-region "
                   "disjoint)")
    m.add_argument("--dx", type=float, help="grid step of files that do not state one "
                   "(default: none; such files are then refused)")
    m.add_argument("--unit", help="length unit of such files, heights in the same unit (default: "
                   "unnamed, 'unit')")
    m.add_argument("--track-region", metavar="X0:X1,Y0:Y1",
                   help="grid points of the track file used, ends exclusive (default: all)")
    m.add_argument("--slider-region", metavar="X0:X1,Y0:Y1",
                   help="grid points of the slider file used (default: all)")
    m.add_argument("--direction", choices=("x", "y"), default="x",
                   help="sliding direction: the files' x (columns) or y (rows)")
    m.add_argument("--slider-face", default="up", metavar="{up,down}",
                   help="up: the slider file was measured face-up, and is turned over onto "
                   "the track about the sliding axis x (after --direction): z_slider(x, y) = "
                   "-h(x, -y); down: its heights are already its face as seen from the track "
                   "(as simulate's slider), used as they are")
    m.add_argument("--level", choices=("plane", "mean", "quadratic", "none"), default="plane",
                   help="levelling of each surface: least-squares plane, mean, quadratic, none")
    m.add_argument("--resample", choices=("fourier", "linear"),
                   help="resample both surfaces to --step when their steps differ (default: "
                   "refuse differing steps)")
    m.add_argument("--step", type=float, help="with --resample: the common step (default: the "
                   "coarsest)")
    m.add_argument("--window", choices=("hann", "none"), default="hann",
                   help="window of the periodogram giving the spectral moments")
    m.add_argument("--rq-star", type=float, help="unit of d0.npy in the surfaces' unit "
                   "(default: the measured sqrt(Rq_track^2 + Rq_slider^2))")
    m.add_argument("--out", required=True, help="output folder (required): new, empty, or a "
                   "run folder clrough wrote, unchanged, of the same inputs (of any, with "
                   "--overwrite)")
    m.set_defaults(run=_scan_measured)


def _add_evt(command: Command) -> None:
    e = command("evt", "theory table: EVT, EVT + 1/2, Gumbel, Preumont, Euler char.")
    e.add_argument("--N", type=float, help="number of independent points (default: (4/pi) L^2)")
    e.add_argument("--delta", type=float, help="spectral bandwidth for Preumont, in [0, 1] "
                   "(default: delta_z of --alpha, --b, --L if given, else no Preumont row)")
    e.add_argument("--L", "--L-tilde", "--L_tilde", dest="L", type=float,
                   help="L_tilde, for the Euler characteristic and N (default: none, no "
                   "Euler-characteristic rows)")
    e.add_argument("--alpha", type=float, help="PSD slope, with --b and --L: delta = delta_z "
                   "(default: none)")
    e.add_argument("--b", type=float, help="kl/ks, with --alpha (default: none)")
    e.set_defaults(run=_evt)


def _add_readers(command: Command) -> None:
    """analyze, export, collect and figures: the commands that read runs and stores."""
    case = ("ALPHA,B,L_TILDE of the store's case (default: its only case; required if it "
            "holds several)")
    a = command("analyze", "statistics, spectra and theories of a run folder, or of one case "
                "of a campaign store")
    a.add_argument("dir", help="a folder written by `clrough simulate`, or a store")
    a.add_argument("--case", type=_case, help=case)
    a.set_defaults(run=_analyze)

    x = command("export", "a run folder, or one case of a store, as netCDF (xarray: dims "
                "draw, u)")
    x.add_argument("dir", help="a folder written by `clrough simulate`, or a store")
    x.add_argument("--out", required=True, help="the netCDF file to write, .nc (required)")
    x.add_argument("--case", type=_case, help=case)
    x.set_defaults(run=_export)

    c = command("collect", "rebuild DIR/summary.csv from a campaign store")
    c.add_argument("dir", help="the store folder")
    c.set_defaults(run=_collect)

    f = command("figures", "the paper's figures and report.html from a run or store")
    f.add_argument("dir", help="a campaign store or a `clrough simulate` folder")
    f.add_argument("--out", required=True, help="folder for the figures and report.html "
                   "(required)")
    f.add_argument("--format", default="png", help="comma-separated: png, pdf, svg")
    f.add_argument("--device", help="device for Fig. 3's example topographies (default: as "
                   "for simulate)")
    f.add_argument("--case", type=_case, help="ALPHA,B,L_TILDE: only this case of the store "
                   "(default: every case)")
    f.set_defaults(run=_figures)


def _add_sweep(command: Command) -> None:
    w = command("sweep", "run a campaign on Dask into a results store")
    w.add_argument("campaign", help="a campaign TOML file, or a built-in: paper, paper-small, "
                   "paper-small-tilt")
    w.add_argument("--out", required=True, help="the store folder, shared by all workers "
                   "(required)")
    w.add_argument("--scheduler", help="address of a running Dask scheduler, tcp://host:port "
                   "(default: an embedded LocalCluster)")
    w.add_argument("--workers", type=int, help="workers of the embedded cluster "
                   "(default: one per GPU plus one for the CPU device)")
    w.add_argument("--device", help="the device every worker uses (default: per worker)")
    w.set_defaults(run=_sweep)



class _StderrHandler(logging.StreamHandler):
    """Writes to ``sys.stderr`` as it is when each record comes (a caller may replace it)."""

    def emit(self, record: logging.LogRecord) -> None:
        self.stream = sys.stderr
        super().emit(record)


@contextmanager
def _log_to_stderr(verbosity: int) -> Iterator[None]:
    """While the block runs, the ``clrough`` loggers' records go to stderr (only there) from
    WARNING, or INFO (``verbosity`` 1), DEBUG (2 or more), ERROR (-1)."""
    level = (logging.ERROR if verbosity < 0
             else max(logging.DEBUG, logging.WARNING - 10 * verbosity))
    logger = logging.getLogger("clrough")
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(name)s: %(levelname)s: %(message)s"))
    saved = logger.level, logger.propagate
    logger.setLevel(level)
    logger.propagate = False
    logger.addHandler(handler)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(saved[0])
        logger.propagate = saved[1]


class _Terminated(Exception):
    """SIGTERM arrived: unwind (outputs stay whole, the cluster closes) as for Ctrl-C."""


def _terminate(signum: int, frame: object) -> None:
    raise _Terminated


@contextmanager
def _terminate_on_sigterm() -> Iterator[None]:
    """While the block runs in the main thread, SIGTERM raises :class:`_Terminated`."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, saved)


STOPPED = ("nothing half-written was left; `clrough sweep` resumes a store where it "
           "stopped")


def main(argv: list[str] | None = None) -> int:
    """Run ``clrough`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit code:
    0, 2 for bad input (one line on stderr), 130 after Ctrl-C, 143 after SIGTERM."""
    from .device import NoPlatformError
    args = parser().parse_args(argv)
    args.quiet = getattr(args, "quiet", False)
    with _log_to_stderr(-1 if args.quiet else getattr(args, "verbose", 0)):
        try:
            with _terminate_on_sigterm():
                return args.run(args) or 0
        except (ParameterError, NoPlatformError) as exc:
            print(f"clrough: error: {exc}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print(f"clrough: interrupted; {STOPPED}", file=sys.stderr)
            return 130
        except _Terminated:
            print(f"clrough: terminated; {STOPPED}", file=sys.stderr)
            return 143


if __name__ == "__main__":
    sys.exit(main())

"""The ``clrough`` argument parser: one sub-parser per command, their shared options."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from .. import __version__
from .commands import (
    _analyze,
    _collect,
    _devices,
    _evt,
    _export,
    _figures,
    _scan_measured,
    _simulate,
    _sweep,
)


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


def _case(text: str) -> tuple:
    """An argparse type: ``ALPHA,B,L_TILDE`` then ``NAME=VALUE`` for a case's extra axes
    (``R_tilde=10``, ``slider_form=sphere``): ``(alpha, b, L_tilde, *(name, value))``."""
    parts = text.split(",")
    pairs = [p.split("=", 1) for p in parts[3:]]
    if any(len(p) != 2 for p in pairs):
        raise argparse.ArgumentTypeError(
            f"{text!r}: three numbers ALPHA,B,L_TILDE, then NAME=VALUE for each extra axis"
        )
    numbers = _numbers(3, "three numbers ALPHA,B,L_TILDE")(",".join(parts[:3]))
    return (*numbers, *((k, v if k == "slider_form" else _number(v, text)) for k, v in pairs))


def _number(value: str, text: str) -> float:
    try:
        return float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: {value!r} is not a number") from None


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
    group.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=argparse.SUPPRESS,
        help="more messages on stderr: -v info, -vv debug (default: warnings and errors)",
    )
    group.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        default=argparse.SUPPRESS,
        help="errors only: no warnings, no progress bars, no summary line from simulate",
    )
    return common


def parser() -> argparse.ArgumentParser:
    """The ``clrough`` argument parser."""
    common = _verbosity_options()
    p = argparse.ArgumentParser(
        prog="clrough",
        parents=[common],
        formatter_class=_HelpFormatter,
        description="The normal motion of a rough slider sliding on a rough track, simulated "
        "on any OpenCL device, with its extreme-value theory. Bad input exits with code 2 and "
        "one line naming the parameter.",
        epilog="The device of a command without --device: $CLROUGH_DEVICE (as --device), else "
        "$PYOPENCL_CTX (PLATFORM[:DEVICE], pyopencl's syntax), else a GPU, else the first "
        "device. `clrough COMMAND --help` for each command's options.",
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def command(name: str, text: str, *parents: argparse.ArgumentParser) -> argparse.ArgumentParser:
        made = sub.add_parser(
            name,
            help=text,
            description=text,
            parents=[common, *parents],
            formatter_class=_HelpFormatter,
        )
        made.set_defaults(python_names={})
        return made

    command("devices", "list OpenCL platforms and devices").set_defaults(run=_devices)
    for add in (_add_simulate, _add_scan, _add_evt, _add_readers, _add_sweep):
        add(command)
    for each in sub.choices.values():
        each.set_defaults(flags=flags(each))
    return p


SAME_NAMES = frozenset(
    {
        "alpha",
        "b",
        "L_tilde",
        "kL_factor",
        "Ls",
        "N",
        "delta",
        "draws",
        "seed",
        "nperseg",
        "track",
        "slider",
    }
)
"""The case's physics and inputs: named on the command line as in Python and the paper
(``invalid alpha=1.5``, ``invalid L_tilde=...``), not as their flags."""


def flags(command: argparse.ArgumentParser) -> dict[str, str]:
    """The flag of each Python parameter name a command's options stand for: an option's
    ``dest`` and each of its spellings, dashes made underscores (``max_memory``:
    ``--max-memory``), plus the command's ``python_names`` (a Python keyword: the dest it is
    given, ``method``: ``scan``), but for :data:`SAME_NAMES`. The CLI shows a
    :class:`~clrough.errors.ParameterError` in these names."""
    spelling = {}
    for action in command._actions:  # argparse lists a parser's options only here
        flag = next((s for s in action.option_strings if s.startswith("--")), None)
        if flag is None or action.dest == "help":
            continue
        for name in (
            action.dest,
            *(s.lstrip("-").replace("-", "_") for s in action.option_strings),
        ):
            spelling.setdefault(name, flag)
    for name, dest in command.get_default("python_names").items():
        spelling[name] = spelling[dest]
    return {name: flag for name, flag in spelling.items() if name not in SAME_NAMES}


Command = Callable[..., argparse.ArgumentParser]


def _run_options() -> argparse.ArgumentParser:
    """The options ``simulate`` and ``scan`` share: how the run is scanned and written."""
    from ..scan import METHODS, SLIDER_DOFS
    from ..scan_names import FOOTPRINT_POLICIES, FORMS

    r = argparse.ArgumentParser(add_help=False)
    r.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a run folder of other parameters or inputs given as --out",
    )
    r.add_argument(
        "--device",
        help="index or name substring, see `clrough devices` (default: "
        "$CLROUGH_DEVICE, else $PYOPENCL_CTX as PLATFORM[:DEVICE], else a GPU, "
        "else the first device)",
    )
    r.add_argument(
        "--scan",
        default="pruned",
        metavar="{" + ",".join(METHODS) + "}",
        help="scan method; all exact and identical",
    )
    r.add_argument(
        "--slider-dof",
        default="fixed",
        metavar="{" + ",".join(SLIDER_DOFS) + "}",
        help="fixed: the paper's slider (z only); tilt: also free to tilt, resting "
        "on 1-3 points (writes d_tilt.npy, tilt_angles.npy, supports.npy, "
        "support_count.npy)",
    )
    r.add_argument(
        "--load-point",
        type=_load_point,
        metavar="X,Y",
        help="with --slider-dof tilt: the load point, fractions of the slider side "
        "from its corner (i, j) = (0, 0) (default: its centre, 0.5,0.5)",
    )
    r.add_argument(
        "--slider-form",
        default="flat",
        metavar="{" + ",".join(FORMS) + "}",
        help="the slider's form: flat (the paper's), sphere (a paraboloid about its "
        "centre), cylinder-x (axis along sliding), cylinder-y (axis across); "
        "with --slider-radius",
    )
    r.add_argument(
        "--slider-form-file",
        metavar="PATH.npy",
        help="the slider's form from a file, instead of --slider-form: its sag "
        "[y, x] of the slider's shape, in units of Rq* for simulate (shape (Ls, "
        "Ls): --dry-run prints Ls), in the surfaces' height unit for scan "
        "(default: none)",
    )
    r.add_argument(
        "--footprint",
        default="warn",
        choices=FOOTPRINT_POLICIES,
        help="with a curved slider whose edge could have held the contact (its "
        "square too small, docs/curved.md): warn, or refuse (exit 2, nothing "
        "written)",
    )
    r.add_argument(
        "--save-surfaces",
        action="store_true",
        help="also write each draw's slider and track heights (slider_XXXX.npy, track_XXXX.npy)",
    )
    return r


def _add_simulate(command: Command) -> None:
    from ..fft import BACKENDS

    s = command("simulate", "simulate draws of a case; write d0.npy, summary.json", _run_options())
    s.add_argument(
        "--model",
        choices=("psd", "white"),
        default="psd",
        help="the paper's PSD or uncorrelated Gaussian heights",
    )
    s.add_argument("--alpha", type=float, help="PSD slope alpha, > 2 (required with --model psd)")
    s.add_argument("--b", type=float, help="kl/ks, in (0, 1] (required with --model psd)")
    s.add_argument(
        "--L",
        "--L-tilde",
        "--L_tilde",
        dest="L",
        type=float,
        help="slider side L_tilde = L/lambda0 (required with --model psd)",
    )
    s.add_argument(
        "--kL-factor",
        type=float,
        help="lowest wavenumber kL = factor/L (cycles per length) (default: 1)",
    )
    s.add_argument(
        "--points-per-wavelength",
        type=float,
        metavar="P",
        help="grid points per shortest wavelength, dx_max = 1/(P ks): an integer in "
        "[4, 64] (default: 12, the paper's)",
    )
    _add_heights(s)
    s.add_argument("--Ls", type=int, help="slider side in points (required with --model white)")
    s.add_argument(
        "--draws", type=int, help="independent draws, not with --target-se (default: 15)"
    )
    s.add_argument(
        "--target-se",
        help="draw until the standard error of the mean of d0 "
        "(Rq*; each draw's mean one sample) is at most this, tested at 5, 10, 15, "
        "... draws: a number > 0, or P%% of the current mean (default: none, "
        "--draws draws)",
    )
    s.add_argument(
        "--max-draws", help="with --target-se: the most draws, an integer >= 5 (default: 1000)"
    )
    s.add_argument("--seed", type=int, default=0, help="seed of the surfaces")
    s.add_argument(
        "--out",
        help="output folder (required unless --dry-run): new, empty, or "
        "a run folder clrough wrote, unchanged, of the same parameters (of any, "
        "with --overwrite), which it replaces whole",
    )
    s.add_argument(
        "--fft",
        metavar="{" + ",".join(BACKENDS) + "}",
        help="FFT backend (default: vkfft on a GPU if installed, else scipy)",
    )
    s.add_argument(
        "--max-memory",
        type=parse_memory,
        help="memory budget, e.g. 12G (default: 80%% of the memory available)",
    )
    s.add_argument(
        "--dry-run",
        action="store_true",
        help="print the plan (grid, slabs, estimated peak memory) and exit",
    )
    s.add_argument(
        "--slider-radius",
        type=float,
        metavar="R_TILDE",
        help="with a curved --slider-form: R_tilde = R Rq*/lambda0**2, the sag is "
        "r_tilde**2/(2 R_tilde) in Rq* with r_tilde in lambda0 (docs/curved.md; "
        "default: none, required with a curved form)",
    )
    for stat, text in (
        ("alpha", "PSD slope alpha, > 2"),
        ("b", "kl/ks, same ks"),
        ("rq", "rms over the track's, >= 0; 0: a smooth slider"),
    ):
        s.add_argument(
            f"--slider-{stat}", type=float, help=f"the slider's own {text} (default: the track's)"
        )
    s.set_defaults(run=_simulate)


def _add_scan(command: Command) -> None:
    m = command(
        "scan",
        "the sliding separation of given surfaces (files: .npy, .npz, .txt, "
        ".xyz, or any SurfaceTopography reads); write d0.npy, summary.json",
        _run_options(),
    )
    m.add_argument("--track", required=True, help="the track's topography file (required)")
    m.add_argument(
        "--slider",
        required=True,
        help="the slider's topography file (required; "
        "may be the track's file, with --track-region and --slider-region "
        "disjoint)",
    )
    m.add_argument(
        "--dx",
        type=float,
        help="grid step of files that do not state one "
        "(default: none; such files are then refused)",
    )
    m.add_argument(
        "--unit",
        help="length unit of such files, heights in the same unit (default: unnamed, 'unit')",
    )
    m.add_argument(
        "--track-region",
        metavar="X0:X1,Y0:Y1",
        help="grid points of the track file used, ends exclusive (default: all)",
    )
    m.add_argument(
        "--slider-region",
        metavar="X0:X1,Y0:Y1",
        help="grid points of the slider file used (default: all)",
    )
    m.add_argument(
        "--direction",
        choices=("x", "y"),
        default="x",
        help="sliding direction: the files' x (columns) or y (rows)",
    )
    m.add_argument(
        "--slider-face",
        default="up",
        metavar="{up,down}",
        help="up: the slider file was measured face-up, and is turned over onto "
        "the track about the sliding axis x (after --direction): z_slider(x, y) = "
        "-h(x, -y); down: its heights are already its face as seen from the track "
        "(as simulate's slider), used as they are",
    )
    m.add_argument(
        "--level",
        choices=("plane", "mean", "quadratic", "none"),
        default="plane",
        help="levelling of each surface: least-squares plane, mean, quadratic, none",
    )
    m.add_argument(
        "--resample",
        choices=("fourier", "linear"),
        help="resample both surfaces to --step when their steps differ (default: "
        "refuse differing steps)",
    )
    m.add_argument(
        "--step", type=float, help="with --resample: the common step (default: the coarsest)"
    )
    m.add_argument(
        "--high-pass-track",
        action="store_true",
        help="remove from both surfaces the wavenumbers |k| < 1/Lx (Lx the "
        "slider's length along the sliding direction; simulate's kL = 1/L): the "
        "track's wavelengths longer than the slider (default: kept)",
    )
    m.add_argument(
        "--window",
        choices=("hann", "none"),
        default="hann",
        help="window of the periodogram giving delta_z and k_s (the other scales "
        "come from the heights and slopes, no window)",
    )
    m.add_argument(
        "--rq-star",
        type=float,
        help="unit of d0.npy in the surfaces' unit "
        "(default: the measured sqrt(Rq_track^2 + Rq_slider^2))",
    )
    m.add_argument(
        "--slider-radius",
        type=float,
        metavar="R",
        help="with a curved --slider-form: its radius R in the surfaces' length "
        "unit (metres for files in metres; not R_tilde: summary.json's measured "
        "record gives R_tilde = R Rq*/lambda0**2) (default: none)",
    )
    m.add_argument(
        "--out",
        required=True,
        help="output folder (required): new, empty, or a "
        "run folder clrough wrote, unchanged, of the same inputs (of any, with "
        "--overwrite)",
    )
    m.set_defaults(
        run=_scan_measured,
        python_names={"method": "scan", "level_method": "level", "resample_method": "resample"},
    )


def _add_heights(parser: argparse.ArgumentParser) -> None:
    """``--skewness`` and ``--kurtosis`` (simulate's heights; evt's theories of them)."""
    parser.add_argument(
        "--skewness",
        type=float,
        metavar="S",
        help="skewness of both surfaces' heights, each seen from outside it "
        "(default 0: Gaussian); Johnson's translation, docs/nongaussian.md",
    )
    parser.add_argument(
        "--kurtosis",
        type=float,
        metavar="K",
        help="kurtosis of both surfaces' heights (default 3: Gaussian; "
        "K > 1 + S**2 + 0.055 to 0.23, K <= 12, |S| <= 3)",
    )


def _add_evt(command: Command) -> None:
    e = command(
        "evt",
        "theory table: EVT, EVT + 1/2, Gumbel, Preumont, Euler char. (and, with --skewness "
        "--kurtosis, the non-Gaussian EVT and EC)",
    )
    e.add_argument("--N", type=float, help="number of independent points (default: (4/pi) L^2)")
    e.add_argument(
        "--delta",
        type=float,
        help="spectral bandwidth for Preumont, in [0, 1] "
        "(default: delta_z of --alpha, --b, --L if given, else no Preumont row)",
    )
    e.add_argument(
        "--L",
        "--L-tilde",
        "--L_tilde",
        dest="L",
        type=float,
        help="L_tilde, for the Euler characteristic and N (default: none, no "
        "Euler-characteristic rows)",
    )
    e.add_argument(
        "--alpha", type=float, help="PSD slope, with --b and --L: delta = delta_z (default: none)"
    )
    e.add_argument("--b", type=float, help="kl/ks, with --alpha (default: none)")
    e.add_argument(
        "--slider-form",
        default="flat",
        help="with --L and --slider-radius: a curved slider's predictions too, "
        "sphere, cylinder-x or cylinder-y (docs/curved.md; default: flat)",
    )
    e.add_argument(
        "--slider-radius",
        type=float,
        metavar="R_TILDE",
        help="R_tilde = R Rq*/lambda0**2 of --slider-form (default: none)",
    )
    _add_heights(e)  # other than 0, 3: the non-Gaussian theories too
    e.set_defaults(run=_evt)


def _add_readers(command: Command) -> None:
    """analyze, export, collect and figures: the commands that read runs and stores."""
    case = (
        "ALPHA,B,L_TILDE of the store's case, then NAME=VALUE for its extra axes where "
        "cases differ in them, e.g. 4,0.46,100,R_tilde=10 (default: its only case; "
        "required if it holds several)"
    )
    a = command(
        "analyze",
        "statistics, spectra and theories of a run folder, or of one case of a campaign store",
    )
    a.add_argument("dir", help="a folder written by `clrough simulate`, or a store")
    a.add_argument("--case", type=_case, help=case)
    a.add_argument(
        "--psd-cut",
        default="nyquist",
        metavar="{nyquist,2ks,ks}",
        help="where the moment integrals of lambda0* and delta* stop: the Nyquist "
        "wavenumber, or 2 or 1 times ks_tilde (analysis.json's "
        "spectral_sensitivity tabulates every choice)",
    )
    a.add_argument(
        "--nperseg",
        type=int,
        help="Welch segment length of the d0 PSD, positions (default: a quarter of the trace)",
    )
    a.add_argument(
        "--psd-window",
        default="hann",
        metavar="{hann,boxcar,blackman}",
        help="Welch's segment window of the d0 PSD",
    )
    a.set_defaults(run=_analyze, python_names={"key": "case", "window": "psd_window"})

    x = command("export", "a run folder, or one case of a store, as netCDF (xarray: dims draw, u)")
    x.add_argument("dir", help="a folder written by `clrough simulate`, or a store")
    x.add_argument("--out", required=True, help="the netCDF file to write, .nc (required)")
    x.add_argument("--case", type=_case, help=case)
    x.add_argument("--overwrite", action="store_true", help="replace an existing --out file")
    x.set_defaults(run=_export, python_names={"key": "case"})

    c = command("collect", "rebuild DIR/summary.csv from a campaign store")
    c.add_argument("dir", help="the store folder")
    c.set_defaults(run=_collect)

    f = command("figures", "the paper's figures and report.html from a run or store")
    f.add_argument("dir", help="a campaign store or a `clrough simulate` folder")
    f.add_argument("--out", required=True, help="folder for the figures and report.html (required)")
    f.add_argument("--format", default="png", help="comma-separated: png, pdf, svg")
    f.add_argument(
        "--device", help="device for Fig. 3's example topographies (default: as for simulate)"
    )
    f.add_argument(
        "--case",
        type=_case,
        help="ALPHA,B,L_TILDE[,NAME=VALUE...]: only this case of the store (default: every case)",
    )
    f.set_defaults(run=_figures, python_names={"key": "case", "formats": "format"})


def _add_sweep(command: Command) -> None:
    w = command("sweep", "run a campaign on Dask into a results store")
    from ..campaign.spec import BUILTIN

    w.add_argument("campaign", help="a campaign TOML file, or a built-in: " + ", ".join(BUILTIN))
    w.add_argument(
        "--out", required=True, help="the store folder, shared by all workers (required)"
    )
    w.add_argument(
        "--scheduler",
        help="address of a running Dask scheduler, tcp://host:port "
        "(default: an embedded LocalCluster)",
    )
    w.add_argument(
        "--workers",
        type=int,
        help="workers of the embedded cluster (default: one per GPU plus one for the CPU device)",
    )
    w.add_argument("--device", help="the device every worker uses (default: per worker)")
    w.set_defaults(run=_sweep)

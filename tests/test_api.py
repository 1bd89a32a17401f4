"""The public API's errors name the Python parameter; the command line shows the same
refusal with its flag (issue 25)."""

import ast
import pickle
from pathlib import Path

import pytest

import clrough as cr
from clrough.cli import main
from clrough.cli.parser import SAME_NAMES, flags, parser

PACKAGE = Path(cr.__file__).parent


def test_simulate_names_the_python_parameter(device):
    model = cr.WhiteNoise(16)
    with pytest.raises(cr.ParameterError) as err:
        cr.simulate(model, scan="fast", device=device)
    assert err.value.name == "scan"
    assert str(err.value) == "invalid scan='fast': must be one of pruned, brute"
    with pytest.raises(
        cr.ParameterError,
        match=r"^invalid scan='brute': must be pruned with "
        r"slider_dof tilt ",
    ):
        cr.Simulation(model, scan="brute", slider_dof="tilt", device=device)
    with pytest.raises(cr.ParameterError, match=r"^invalid max_memory=-1: "):
        cr.Simulation(model, max_memory=-1, device=device)


def test_the_command_line_shows_the_flag(tmp_path, capsys):
    """The same refusal, each name spelt as its flag: the one line the CLI always printed."""
    out = tmp_path / "run"
    assert (
        main(["simulate", "--model", "white", "--Ls", "16", "--scan", "fast", "--out", str(out)])
        == 2
    )
    assert capsys.readouterr().err == (
        "clrough: error: invalid --scan='fast': must be one of pruned, brute\n"
    )
    assert (
        main(
            [
                "simulate",
                "--model",
                "white",
                "--Ls",
                "16",
                "--scan",
                "brute",
                "--slider-dof",
                "tilt",
                "--out",
                str(out),
            ]
        )
        == 2
    )
    assert capsys.readouterr().err.startswith(
        "clrough: error: invalid --scan='brute': must be pruned with --slider-dof tilt "
    )
    assert not out.exists()


def test_a_message_spells_each_name_it_is_given():
    exc = cr.ParameterError(
        "track_region", "disjoint from {slider_region} (of {start, stop})", "0:2,0:2"
    )
    assert str(exc) == (
        "invalid track_region='0:2,0:2': must be disjoint from slider_region (of {start, stop})"
    )
    shown = exc.message({"track_region": "--track-region", "slider_region": "--slider-region"})
    assert shown == (
        "invalid --track-region='0:2,0:2': must be disjoint from --slider-region (of {start, stop})"
    )
    assert cr.ParameterError("track grid step ({dx})", "given").message({"dx": "--dx"}) == (
        "invalid track grid step (--dx): must be given"
    )


def test_a_parameter_error_pickles_whole():
    """Dask returns a worker's exception pickled: name, allowed and value survive."""
    exc = cr.ParameterError("scan", "pruned with {slider_dof} tilt", "brute")
    back = pickle.loads(pickle.dumps(exc))
    assert (back.name, back.allowed, back.value, str(back)) == (
        exc.name,
        exc.allowed,
        exc.value,
        str(exc),
    )


def test_each_command_maps_its_options_to_their_flags():
    """Derived from argparse: every option's dest and spellings (dashes made underscores) name
    its first long flag, but the case's physics (named as in Python on both sides)."""
    commands = parser()._subparsers._group_actions[0].choices
    for name, command in commands.items():
        spelling = flags(command)
        assert spelling == command.get_default("flags"), name
        for action in command._actions:
            long = [s for s in action.option_strings if s.startswith("--")]
            if long and action.dest not in SAME_NAMES | {"help"}:
                assert spelling[action.dest] == long[0], (name, action.dest)
    assert flags(commands["simulate"])["max_memory"] == "--max-memory"
    assert flags(commands["scan"])["method"] == "--scan"
    assert flags(commands["analyze"])["window"] == "--psd-window"
    assert flags(commands["scan"])["window"] == "--window"
    assert "alpha" not in flags(commands["simulate"])


def _raised_names(path: Path) -> list[tuple[int, str]]:
    """The names (string constants, f-strings unparsed) that ``path`` passes a
    ParameterError, ``real`` or a ``name=``/``where=`` default."""
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) in (
            "ParameterError",
            "real",
        ):
            first = node.args[0 if node.func.id == "ParameterError" else 1 :][:1]
            names += [(node.lineno, ast.unparse(a)) for a in first]
        if isinstance(node, ast.FunctionDef):
            args = node.args.args[len(node.args.args) - len(node.args.defaults) :]
            names += [
                (node.lineno, ast.unparse(d))
                for a, d in zip(args, node.args.defaults)
                if a.arg in ("name", "where", "cap_name")
            ]
    return names


def test_the_python_layer_names_no_flag():
    """Below the CLI, every refusal names the Python parameter (``scan``, not ``--scan``)."""
    flagged = [
        f"{path.relative_to(PACKAGE)}:{line}: {name}"
        for path in PACKAGE.rglob("*.py")
        if "cli" not in path.parts
        for line, name in _raised_names(path)
        if "--" in name
    ]
    assert not flagged, flagged

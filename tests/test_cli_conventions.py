"""The command line's conventions (issue 16): version, verbosity, device environment, help."""

import logging
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pyopencl as cl
import pytest

from clrough.cli import main
from clrough.device import all_devices, find_device
from clrough.errors import ParameterError
from clrough.fft import BACKENDS
from clrough.scan import METHODS

ROOT = Path(__file__).resolve().parents[1]
VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
DRY_RUN = ["simulate", "--alpha", "4", "--b", "0.46", "--L", "8", "--dry-run"]


@pytest.fixture(autouse=True)
def no_device_environment(monkeypatch):
    monkeypatch.delenv("CLROUGH_DEVICE", raising=False)
    monkeypatch.delenv("PYOPENCL_CTX", raising=False)


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out == f"clrough {VERSION}\n"


def test_python_m_clrough_is_clrough():
    done = subprocess.run(
        [sys.executable, "-m", "clrough", "--version"], capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout == f"clrough {VERSION}\n"


def test_citation_and_licence_agree_with_pyproject():
    citation = (ROOT / "CITATION.cff").read_text()
    assert re.search(r"^version: (\S+)$", citation, re.M).group(1) == VERSION
    assert re.search(r"^license: (\S+)$", citation, re.M).group(1) == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")


def _levels(err):
    """The logging levels of the log lines in stderr (``module: LEVEL: message``)."""
    return {m.group(1) for m in re.finditer(r"^clrough[\w.]*: ([A-Z]+): ", err, re.M)}


def test_verbosity_quiet_and_verbose(monkeypatch, capsys):
    monkeypatch.setenv("CLROUGH_DEVICE", "99")  # `devices` lists all, and warns that it is bad
    assert main(["devices"]) == 0
    out, err = capsys.readouterr()
    assert out.startswith("0: ") and _levels(err) == {"WARNING"} and "$CLROUGH_DEVICE" in err
    for args in (["-q", "devices"], ["devices", "--quiet"]):
        assert main(args) == 0
        out, err = capsys.readouterr()
        assert out.startswith("0: ") and err == ""

    monkeypatch.delenv("CLROUGH_DEVICE")
    assert main(["devices"]) == 0
    assert capsys.readouterr().err == ""
    for args in (["-v", "devices"], ["devices", "-v"]):
        assert main(args) == 0
        err = capsys.readouterr().err
        assert _levels(err) == {"INFO"}
        assert all_devices()[0].name.strip() in err and "(the default" in err
    assert main(["-vv", "devices"]) == 0
    assert _levels(capsys.readouterr().err) == {"INFO", "DEBUG"}


def test_main_leaves_logging_as_it_found_it():
    logger = logging.getLogger("clrough")
    before = logger.level, logger.propagate, list(logger.handlers)
    assert main(["-q", "evt", "--N", "100"]) == 0
    assert (logger.level, logger.propagate, list(logger.handlers)) == before


@pytest.mark.parametrize("value", ["0:0", "0", "0:", ":0"])
def test_pyopencl_ctx_selects_the_device(monkeypatch, capsys, value):
    monkeypatch.setenv("PYOPENCL_CTX", value)
    assert find_device() == all_devices()[0]
    assert main(["-v", "devices"]) == 0
    assert f"(from $PYOPENCL_CTX={value!r})" in capsys.readouterr().err


def test_device_precedence(monkeypatch):
    """--device > $CLROUGH_DEVICE > $PYOPENCL_CTX: a bad value of a later one is never read."""
    monkeypatch.setenv("PYOPENCL_CTX", "7:7")
    monkeypatch.setenv("CLROUGH_DEVICE", "0")
    assert find_device() == all_devices()[0]
    monkeypatch.setenv("CLROUGH_DEVICE", "no-such-device")
    assert find_device("0") == all_devices()[0]
    with pytest.raises(ParameterError, match=r"invalid \$CLROUGH_DEVICE='no-such-device'"):
        find_device()


class _Platform:
    def __init__(self, name, count):
        self.name = name
        self.devices = [_Device(f"{name} device {i}", self) for i in range(count)]

    def get_devices(self):
        return self.devices


class _Device:
    type = cl.device_type.CPU

    def __init__(self, name, platform):
        self.name, self.platform = name, platform


@pytest.mark.parametrize(
    "value, platform, device",
    [
        ("1:0", 1, 0),
        ("1", 1, 0),
        ("0:1", 0, 1),
        ("0", 0, 0),
        ("beta:2", 1, 2),
        ("1:device 1", 1, 1),
    ],
)
def test_pyopencl_ctx_is_platform_then_device(monkeypatch, value, platform, device):
    platforms = [_Platform("alpha", 2), _Platform("beta", 3)]
    monkeypatch.setattr(cl, "get_platforms", lambda: platforms)
    monkeypatch.setenv("PYOPENCL_CTX", value)
    assert find_device() is platforms[platform].devices[device]


@pytest.mark.parametrize("value", ["7:7", "0:7", "a:b:c", "0:0,1"])
def test_bad_pyopencl_ctx_is_one_line_and_exit_2(monkeypatch, capsys, value):
    monkeypatch.setenv("PYOPENCL_CTX", value)
    assert main(DRY_RUN) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert err.startswith(f"clrough: error: invalid $PYOPENCL_CTX={value!r}") and "0:0: " in err


def test_bad_pyopencl_ctx_in_a_fresh_process_has_no_traceback():
    env = {**os.environ, "PYOPENCL_CTX": "7:7"}  # the fixture took CLROUGH_DEVICE out
    done = subprocess.run(
        [sys.executable, "-m", "clrough", *DRY_RUN], capture_output=True, text=True, env=env
    )
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith("clrough: error: invalid $PYOPENCL_CTX='7:7'")
    assert len(done.stderr.strip().splitlines()) == 1


def _help(capsys, *command):
    with pytest.raises(SystemExit) as exc:
        main([*command, "--help"])
    assert exc.value.code == 0
    return capsys.readouterr().out


def _option_entries(text):
    """``{option: its entry in --help, joined on one line}``."""
    entries, current = {}, None
    for line in text.splitlines():
        start = re.match(r"  (-[-\w]+)", line)
        if start:
            current = entries.setdefault(start.group(1), [])
        elif not line.startswith("    "):
            current = None
        if current is not None:
            current.append(line.strip())
    return {option: " ".join(lines) for option, lines in entries.items()}


def test_help_gives_defaults_and_choices(capsys):
    top = _help(capsys)
    assert all(option in top for option in ("--verbose", "--quiet", "--version"))
    commands = re.search(r"\{([a-z,]+)\}", top).group(1).split(",")
    assert {"devices", "simulate", "evt", "sweep", "figures"} <= set(commands)
    for command in commands:
        text = _help(capsys, command)
        assert "default" in text, command
        for option, entry in _option_entries(text).items():
            if re.match(r"--[\w-]+ [A-Z{]", entry):  # takes a value
                assert "default" in entry or "required" in entry, (command, entry)
    simulate = _option_entries(_help(capsys, "simulate"))
    assert "{psd,white}" in simulate["--model"] and "(default: psd)" in simulate["--model"]
    assert "{" + ",".join(BACKENDS) + "}" in simulate["--fft"]
    assert "{" + ",".join(METHODS) + "}" in simulate["--scan"]
    assert "(default: pruned)" in simulate["--scan"] and "(default: 15)" in simulate["--draws"]
    assert "(default: 0)" in simulate["--seed"]


def test_a_reader_that_goes_away_ends_the_command_quietly():
    """stdout a pipe whose reader has gone (``clrough ... | head``): exit 141, no traceback."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "clrough.cli", "simulate", "--alpha", "3.2", "--b", "0.46"]
        + ["--L", "8", "--dry-run"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # before the interpreter has even imported clrough
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141 and "Traceback" not in err

"""Imports run one way, down the architecture: model -> surfaces -> scan -> analysis and
theory -> runs -> campaigns -> figures -> CLI; and parsing a campaign loads no OpenCL
(issue 27)."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import clrough

PACKAGE = Path(clrough.__file__).parent
LAYERS = [
    {"errors", "memory", "spectral"},
    {"io", "device", "model", "scan_names", "target"},
    {"plan", "fft"},
    {"surface", "topography", "scan"},
    {"analysis", "evt"},
    {"summary"},
    {"case"},
    {"simulate", "store"},
    {"measured", "results"},
    {"export", "campaign", "figures"},
    {"report"},
    {"cli"},
    {"__main__"},
]
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def unit(path: Path) -> str:
    """The top-level unit of clrough a file belongs to (``scan`` for scan/pruned.py)."""
    return path.relative_to(PACKAGE).with_suffix("").parts[0]


def imported_units(path: Path) -> set[str]:
    """The clrough units a file imports at run time (not under ``if TYPE_CHECKING``)."""
    tree = ast.parse(path.read_text())
    typing_only = {
        id(n)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for n in ast.walk(node)
    }
    inside = path.relative_to(PACKAGE).parent.parts
    units = set()
    for node in ast.walk(tree):
        if id(node) in typing_only or not isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.ImportFrom) and node.level:
            parts = [*inside[: len(inside) - node.level + 1], *(node.module or "").split(".")]
            parts = [p for p in parts if p]
            names = [parts[0]] if parts else [a.name for a in node.names]
        else:
            modules = (
                [node.module] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
            )
            names = [m.split(".")[1] for m in modules if m.startswith("clrough.")]
        units.update(names)
    return units - {unit(path)} - {"__version__"}


def test_every_unit_has_a_layer():
    found = {unit(p) for p in PACKAGE.rglob("*.py")} - {"__init__"}
    assert found - {"campaigns", "kernels"} <= set(RANK), found - set(RANK)


def test_imports_run_down_the_layers():
    upward = []
    for path in PACKAGE.rglob("*.py"):
        here = unit(path)
        for target in imported_units(path):
            if here in RANK and target in RANK and RANK[target] >= RANK[here]:
                upward.append(f"{path.relative_to(PACKAGE)} imports {target}")
    assert not upward, upward


def loads_pyopencl(code: str) -> bool:
    """Whether running ``code`` in a fresh interpreter leaves pyopencl in sys.modules."""
    out = subprocess.run(
        [sys.executable, "-c", f"import sys\n{code}\nprint('pyopencl' in sys.modules)"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return out.strip().splitlines()[-1] == "True"


def test_importing_clrough_loads_no_opencl():
    """The public API is imported lazily (PEP 562): ``import clrough``, listing it and the
    theory (``clrough.evt``) load no OpenCL; a name that needs it does, when first used."""
    assert not loads_pyopencl("import clrough\ndir(clrough)\nclrough.__version__")
    assert not loads_pyopencl(
        "import clrough as cr\ncr.evt.predictions(N=100.0)\ncr.ParameterError"
    )
    assert loads_pyopencl("import clrough as cr\ncr.simulate")
    assert not loads_pyopencl(
        "import clrough.errors\nimport clrough as cr\n"
        "assert cr.ParameterError is clrough.errors.ParameterError"
    )


def test_every_public_name_resolves():
    """Each name of ``clrough.__all__`` is what its module defines (the function
    ``simulate``, not the submodule of that name, even once the submodule is imported), and
    ``dir`` lists it."""
    import importlib

    homes = {
        name: module
        for module in ("case", "errors", "measured", "model", "results", "simulate")
        for name in dir(importlib.import_module(f"clrough.{module}"))
    }
    for name in clrough.__all__:
        value = getattr(clrough, name)
        if name == "evt":
            assert value is importlib.import_module("clrough.evt")
        elif name != "__version__":
            home = importlib.import_module(f"clrough.{homes[name]}")
            assert value is getattr(home, name), name
    assert clrough.simulate.__name__ == "simulate" and callable(clrough.simulate)
    assert set(clrough.__all__) <= set(dir(clrough))
    assert len(clrough.__all__) == len(set(clrough.__all__))
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        clrough.nothing  # noqa: B018


def test_parsing_a_campaign_loads_no_opencl():
    for name in ("paper-small", "paper-small-tilt", "smoke"):
        assert not loads_pyopencl(f"import clrough.campaign as c\nc.load_campaign('{name}')")


def test_the_scan_method_names_are_its_strategies():
    """``clrough.scan.METHODS`` (from clrough.scan_names, for the campaign) names the
    strategies, in their order."""
    from clrough import scan, scan_names

    assert scan.METHODS is scan_names.METHODS == tuple(scan.STRATEGIES)
    assert scan.SLIDER_DOFS is scan_names.SLIDER_DOFS


def test_every_module_imports():
    """Each module of the package imports on its own (the optional FFT backends where their
    libraries are installed), so a name a module re-exports cannot vanish unnoticed."""
    import importlib
    import importlib.util
    import pkgutil

    optional = {"clrough.fft.clfft": "gpyfft", "clrough.fft.vkfft": "pyvkfft"}
    for module in pkgutil.walk_packages(clrough.__path__, "clrough."):
        needs = optional.get(module.name)
        if module.name.endswith("__main__") or (needs and not importlib.util.find_spec(needs)):
            continue
        importlib.import_module(module.name)

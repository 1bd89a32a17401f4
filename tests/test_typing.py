"""The public API of the results, theory and storage modules is annotated (issue 17)."""

import importlib
import inspect
from functools import cached_property

import pytest

EVT = [
    "evt." + m
    for m in (
        "base",
        "euler",
        "gumbel",
        "maxgauss",
        "order",
        "semiempirical",
        "table",
        "theories",
        "tilt",
    )
]
ANALYSIS = ["analysis." + m for m in ("base", "fits", "laws", "spectrum", "statistics")]
STORE = ["store." + m for m in ("draws", "claims", "folder", "grouping")]
CAMPAIGN = ["campaign." + m for m in ("spec", "worker", "cluster", "runner")]
IO = ["io." + m for m in ("atomic", "folder", "lock", "read")]
MODULES = [
    "evt",
    *EVT,
    "analysis",
    *ANALYSIS,
    "case",
    "results",
    "store",
    *STORE,
    "campaign",
    *CAMPAIGN,
    "io",
    *IO,
    "export",
    "device",
    "errors",
    "summary",
]


def _public_callables(module):
    """``(qualified name, function)`` of the module's own public functions, and of its public
    classes' public methods, properties and ``__init__`` (dataclass-made ones left out)."""
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_") and attr != "__init__":
                    continue
                if isinstance(member, (classmethod, staticmethod)):
                    member = member.__func__
                elif isinstance(member, property):
                    member = member.fget
                elif isinstance(member, cached_property):
                    member = member.func
                if inspect.isfunction(member):
                    yield f"{name}.{attr}", member


@pytest.mark.parametrize("name", MODULES)
def test_public_callables_are_annotated(name):
    module = importlib.import_module(f"clrough.{name}")
    missing = []
    for qualname, f in _public_callables(module):
        signature = inspect.signature(f)
        bare = [
            p.name
            for p in signature.parameters.values()
            if p.annotation is inspect.Parameter.empty and p.name not in ("self", "cls")
        ]
        if signature.return_annotation is inspect.Signature.empty:
            bare.append("return")
        if bare:
            missing.append(f"{qualname}: {', '.join(bare)}")
    assert not missing, f"clrough.{name}: unannotated " + "; ".join(missing)

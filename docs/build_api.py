"""Build the API reference of clrough from its docstrings into ``docs/api/``, with pdoc.

    pip install -e ".[docs]" && python docs/build_api.py

Exits non-zero if pdoc fails or warns (a module that does not import, an annotation that does
not resolve...), so that CI catches a reference that rots. pdoc does not report a
cross-reference that resolves to nothing (it leaves it as plain text), so neither can this.

Importing clrough needs no OpenCL device. The optional FFT backends' libraries (pyvkfft,
gpyfft) are replaced, where they are not installed, by stand-in modules, so that the reference
is whole on any machine.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
import types
import warnings
from pathlib import Path

import pdoc
import pdoc.render

OUT = Path(__file__).resolve().parent / "api"
OPTIONAL = {"pyvkfft": ["pyvkfft.opencl"], "gpyfft": ["gpyfft.fft"]}


class _StandIn(types.ModuleType):
    """A missing optional library: each public attribute is an empty class of its name."""

    def __getattr__(self, name: str) -> type:
        if name.startswith("__"):
            raise AttributeError(name)
        return type(name, (), {"__module__": self.__name__})


def stand_in_for_missing(optional: dict[str, list[str]]) -> list[str]:
    """Put a :class:`_StandIn` in ``sys.modules`` for each package not installed (and for
    its listed submodules); returns the packages replaced."""
    missing = [name for name in optional if importlib.util.find_spec(name) is None]
    for name in missing:
        for module in (name, *optional[name]):
            sys.modules[module] = _StandIn(module)
    return missing


def build(out: Path = OUT) -> list[str]:
    """Write the reference into ``out`` (replaced whole); returns pdoc's warnings."""
    from clrough import __version__
    shutil.rmtree(out, ignore_errors=True)
    pdoc.render.configure(docformat="numpy", footer_text=f"clrough {__version__}")
    pdoc_dir = Path(pdoc.__file__).parent
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc("clrough", output_directory=out)
    return [str(w.message) for w in caught if Path(w.filename).is_relative_to(pdoc_dir)]


def main() -> int:
    """Build the reference; 0 if pdoc raised no warning, else 1 (each warning on stderr)."""
    replaced = stand_in_for_missing(OPTIONAL)
    if replaced:
        print(f"stand-ins for the missing optional {', '.join(replaced)}", file=sys.stderr)
    problems = build()
    for problem in problems:
        print(f"pdoc: {problem}", file=sys.stderr)
    print(f"{OUT / 'index.html'}: {'FAILED, ' if problems else ''}{len(problems)} warnings")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

"""Sphinx configuration of clrough's documentation site.

    pip install -e ".[docs]"
    python -m sphinx -W --keep-going -b html docs docs/_build/html

Sphinx with MyST (myst-nb) reads the Markdown pages already in ``docs/`` as they are, executes
the tutorial (``docs/tutorial.md``, a MyST notebook) on the default OpenCL device at every
build, and takes the curated API page from the docstrings (autodoc, numpy style through
napoleon). ``-W`` makes every warning an error, among them a link to a page or heading that
does not exist (myst's cross-reference warnings) and a page in no table of contents.

At build time: ``_generated/citation.bib`` is written from ``CITATION.cff`` (How to cite), the
pdoc reference of every module is built into the site under ``reference/``
(``docs/build_api.py``, failing on pdoc's warnings), and the pages that other work adds
(:data:`OPTIONAL_PAGES`) enter the tables of contents where they exist.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import cff_bibtex  # noqa: E402  (docs/cff_bibtex.py)

from clrough import __version__  # noqa: E402

project = "clrough"
author = "the clrough authors"
copyright = "the clrough authors, MIT licence"
release = version = __version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.napoleon"]  # no MathJax: no CDN
exclude_patterns = ["_build", "_generated/*.md", "api", "runs", "report", "jupyter_execute",
                    "**/.ipynb_checkpoints", "measured_example.py",
                    "long-description.md"]  # the package index's page (pyproject readme)
source_suffix = {".md": "myst-nb", ".rst": "restructuredtext"}

myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3  # [text](page.md#a-heading) is checked: a missing heading warns
suppress_warnings: list[str] = []  # nothing hidden: every warning fails the build

nb_execution_mode = "force"  # the tutorial runs at every build, on the default device
nb_execution_timeout = 900
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

autodoc_typehints = "description"
autodoc_member_order = "bysource"
napoleon_google_docstring = False
napoleon_numpy_docstring = True

html_theme = "furo"
html_title = f"clrough {__version__}"
html_static_path: list[str] = []

OPTIONAL_PAGES = {"curved": "?curved", "nongaussian": "?nongaussian"}
"""Pages written on other branches: a toctree line ``?name`` stands for ``name`` where
``docs/name.md`` exists and is dropped where it does not (so today's build passes)."""


def optional_pages(app, docname: str, source: list[str]) -> None:
    """Resolve the ``?name`` toctree lines of :data:`OPTIONAL_PAGES`."""
    for name, marker in OPTIONAL_PAGES.items():
        line = f"{marker}\n"
        if line in source[0]:
            source[0] = source[0].replace(line, f"{name}\n" if (HERE / f"{name}.md").exists()
                                          else "")


def write_citation(app) -> None:
    """``_generated/citation.bib`` from ``CITATION.cff`` (the How to cite page includes it)."""
    out = HERE / "_generated"
    out.mkdir(exist_ok=True)
    (out / "citation.bib").write_text(cff_bibtex.bibtex(ROOT / "CITATION.cff"), "utf-8")


def pdoc_reference(app, exception) -> None:
    """The pdoc reference of every module into the site's ``reference/`` folder."""
    if exception is not None or app.builder.name != "html":
        return
    import build_api  # docs/build_api.py

    replaced = build_api.stand_in_for_missing(build_api.OPTIONAL)
    problems = build_api.build()
    if problems:
        raise RuntimeError("pdoc warned:\n" + "\n".join(problems))
    target = Path(app.outdir) / "reference"
    shutil.rmtree(target, ignore_errors=True)
    shutil.copytree(build_api.OUT, target)
    if not (target / "clrough.html").is_file():  # api.md links to it
        raise RuntimeError(f"pdoc wrote no {target / 'clrough.html'}")
    for name in replaced:
        sys.modules.pop(name, None)


def execution_times(app, exception) -> None:
    """Print how long each executed page (the tutorial) took, on every build."""
    if exception is not None:
        return
    from myst_nb.sphinx_ import NbMetadataCollector

    for docname in sorted(app.env.found_docs):
        data = NbMetadataCollector.get_exec_data(app.env, docname)
        if data and data.get("runtime") is not None:
            print(f"{docname}: executed in {data['runtime']:.1f} s ({data['method']})")


def setup(app):
    app.connect("source-read", optional_pages)
    app.connect("builder-inited", write_citation)
    app.connect("build-finished", pdoc_reference)
    app.connect("build-finished", execution_times)

"""What README and the site's first pages show runs as shown.

README's Python quick start (and the same code on the site's front page and quick start) runs
as written, in a fresh process and an empty folder, and writes its figure; README's main job
runs as written (its commands, with ``.venv/bin/clrough`` the installed ``clrough``) and
gives the same d0 as the Python API for the same seed; README's set-up commands are the ones
CI (``.ci/run``) runs.
"""

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "docs" / "quickstart.md", ROOT / "docs" / "index.md"]


def fenced(text: str, language: str) -> list[str]:
    """The fenced code blocks of ``language`` in Markdown text, in order."""
    return re.findall(rf"^```{language}\n(.*?)^```", text, re.S | re.M)


def code_blocks(path: Path, language: str) -> list[str]:
    """The fenced code blocks of ``language`` in a Markdown file, in order."""
    return fenced(path.read_text("utf-8"), language)


def section(path: Path, heading: str) -> str:
    """The text of a ``## heading`` section of a Markdown file, up to the next heading."""
    match = re.search(
        rf"^## {re.escape(heading)}\n(.*?)(?=^## |\Z)", path.read_text("utf-8"), re.S | re.M
    )
    assert match, f"{path.name} has no section '## {heading}'"
    return match.group(1)


def quick_starts() -> list[tuple[str, str]]:
    """(page, code) of every Python block that starts with ``import clrough as cr``."""
    return [
        (path.name, code)
        for path in PAGES
        for code in code_blocks(path, "python")
        if code.startswith("import clrough as cr")
    ]


def test_the_pages_have_a_quick_start():
    """README, the quick start and the front page each show one (else the test below runs
    nothing for them)."""
    assert sorted({page for page, _ in quick_starts()}) == sorted(p.name for p in PAGES)


@pytest.mark.slow
@pytest.mark.parametrize("page,code", quick_starts(), ids=lambda v: v if v.endswith("md") else "")
def test_quick_start_runs_as_written(page, code, tmp_path):
    """The block runs in a fresh interpreter in an empty folder; a block that saves a figure
    leaves a PNG (its signature) there."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, check=True, timeout=600)
    for name in re.findall(r"savefig\(\"([^\"]+)\"\)", code):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", (page, name)


def main_job() -> list[list[str]]:
    """README's main job: each line of its shell block as arguments."""
    (block,) = fenced(section(ROOT / "README.md", "The main job"), "sh")
    return [shlex.split(line) for line in block.splitlines() if line.strip()]


@pytest.mark.slow
def test_main_job_runs_as_written(tmp_path):
    """Each command of README's main job exits 0 from an empty folder; the run it writes has
    the d0 that the Python API gives for the same case and seed, bit for bit."""
    from clrough.model import Model
    from clrough.simulate import simulate

    commands = main_job()
    assert [c[:2] for c in commands] == [
        [".venv/bin/clrough", "simulate"],
        [".venv/bin/clrough", "analyze"],
    ]
    for command in commands:
        subprocess.run(
            [sys.executable, "-m", "clrough", *command[1:]], cwd=tmp_path, check=True, timeout=600
        )
    simulate_args = commands[0]
    value = {
        flag: simulate_args[i + 1] for i, flag in enumerate(simulate_args) if flag.startswith("--")
    }
    out = tmp_path / value["--out"]
    assert (out / "analysis.json").is_file()
    model = Model.from_dimensionless(
        alpha=float(value["--alpha"]), b=float(value["--b"]), L_tilde=float(value["--L"])
    )
    run = simulate(model, draws=int(value["--draws"]), seed=int(value["--seed"]))
    assert np.array_equal(np.load(out / "d0.npy"), run.d0)


def test_quick_start_page_shows_the_main_job():
    """docs/quickstart.md shows README's main job, the same commands."""
    readme = fenced(section(ROOT / "README.md", "The main job"), "sh")
    assert readme[0] in code_blocks(ROOT / "docs" / "quickstart.md", "sh")


def test_ci_runs_the_set_up_commands_readme_shows():
    """README's install and test commands are, verbatim, lines that ``.ci/run`` runs."""
    blocks = fenced(section(ROOT / "README.md", "Set-up"), "sh")
    commands = [line for block in blocks for line in block.splitlines() if line.strip()]
    ci = (ROOT / ".ci" / "run").read_text("utf-8").splitlines()
    assert len(commands) == 2
    for command in commands:
        assert command in ci, command


def _slug(heading: str) -> str:
    """A heading's anchor as GitHub and myst (``myst_heading_anchors``) write it."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def test_readme_links_resolve():
    """Each relative link and image of README names a file of the repository, and a link's
    ``#anchor`` a heading of that file (the long description's links stay whole)."""
    text = (ROOT / "README.md").read_text("utf-8")
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    local = [t for t in targets if "://" not in t]
    assert local, "README links to no page"
    for target in local:
        path, _, anchor = target.partition("#")
        assert (ROOT / path).is_file(), target
        if anchor:
            headings = re.findall(r"^#+ (.+)$", (ROOT / path).read_text("utf-8"), re.M)
            assert anchor in {_slug(h) for h in headings}, target


def test_readme_speed_is_its_benchmark_json():
    """README's speed headline is the benchmark results it names: each draw/bare-FFT ratio
    (to the one decimal shown), the campaign's wall and bare-FFT seconds, the machine's CPU
    and the OpenCL driver the JSON recorded."""
    text = section(ROOT / "README.md", "Speed")
    names = re.findall(r"bench/results/[\w.-]+\.json", text)
    assert names, "README's speed section names no benchmark result"
    for name in names:
        result = json.loads((ROOT / name).read_text("utf-8"))
        assert result["machine"]["cpu"] in text, name
        assert f"PoCL {result['device']['driver']}" in text, name
        runs = result["results"].get("cases", [result["results"]])
        for run in runs:
            assert f"**{run['draw_over_bare_fft']:.1f}×**" in text, (name, run.get("L_tilde"))
        if result["benchmark"] == "campaign":
            assert f"{runs[0]['wall_s']:.1f} s wall" in text
            assert f"against {runs[0]['bare_fft_s']:.1f} s" in text

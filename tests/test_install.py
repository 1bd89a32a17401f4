import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_wheel_works_outside_the_source_tree(tmp_path):
    """A built wheel carries the kernels: installed elsewhere, it builds them and runs."""
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "-q",
            "--no-deps",
            "-w",
            str(tmp_path / "dist"),
            str(ROOT),
        ],
        check=True,
    )
    (wheel,) = (tmp_path / "dist").glob("clrough-*.whl")
    site = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--target",
            str(site),
            str(wheel),
        ],
        check=True,
    )
    script = (
        "import clrough, clrough.figures, numpy as np\n"
        "from clrough.scan import scan, scan_reference\n"
        "t = np.random.default_rng(0).standard_normal((7, 40)).astype(np.float32)\n"
        "s = t[:, :7].copy()\n"
        "assert np.array_equal(scan(t, s), scan_reference(t, s))\n"
        "print(clrough.__file__)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(site)}
    out = subprocess.run(
        [sys.executable, "-c", script],
        cwd=tmp_path,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    assert Path(out.strip()).is_relative_to(site)


def test_every_subpackage_is_in_the_wheel():
    """pyproject.toml lists its packages by name: every folder of ``clrough/`` with an
    ``__init__.py`` is among them (a new subpackage is otherwise left out of the wheel)."""
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {
        ".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "clrough").rglob("__init__.py")
    }
    assert found | {"clrough.kernels"} == set(config["packages"])

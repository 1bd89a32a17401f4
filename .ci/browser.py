"""Open pages in headless Chromium and check them: every image loaded, no console error.

    python .ci/browser.py OUT_DIR PAGE.html [PAGE.html ...]

Drives the system's Chromium (Debian's ``chromium`` package, ``$CHROMIUM`` or
``/usr/bin/chromium``) through Playwright (the ``browser`` extra; Playwright's own browser
downloads are not used). For each page: waits for the load event, then requires every
``<img>`` to be complete with ``naturalWidth > 0``, no console message of type ``error``, no
uncaught page error and no failed request; writes a full-page screenshot
``OUT_DIR/<page's parent>-<page's stem>.png``. Prints one line per page; exits 1 if any
page fails, naming what failed.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from playwright.sync_api import Browser, sync_playwright

IMAGES = "[...document.images].map(i => [i.currentSrc.slice(0, 80), i.complete, i.naturalWidth])"


def check(browser: Browser, page_path: Path, out_dir: Path) -> list[str]:
    """The problems of one page (none: it passed); its screenshot into ``out_dir``."""
    problems: list[str] = []
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    page.on("console", lambda m: m.type == "error" and problems.append(f"console: {m.text}"))
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url[:80]} "
                                                       f"({r.failure})"))
    page.goto(page_path.resolve().as_uri(), wait_until="load")
    images = page.evaluate(IMAGES)
    if not images:
        problems.append("no image on the page")
    problems += [f"image not loaded: {src}" for src, complete, width in images
                 if not (complete and width > 0)]
    shot = out_dir / f"{page_path.parent.name}-{page_path.stem}.png"
    page.screenshot(path=str(shot), full_page=True)
    page.close()
    print(f"{page_path}: {len(images)} images, {'FAILED' if problems else 'ok'}; "
          f"screenshot {shot}")
    return problems


def main(argv: list[str]) -> int:
    """Check each page named in ``argv[1:]``; 0 if all pass."""
    out_dir, pages = Path(argv[0]), [Path(p) for p in argv[1:]]
    out_dir.mkdir(parents=True, exist_ok=True)
    executable = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    failed = 0
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable,
                                             args=["--no-sandbox", "--disable-gpu"])
        print(f"Chromium {browser.version} ({executable})")
        for path in pages:
            problems = check(browser, path, out_dir)
            for problem in problems:
                print(f"  {problem}", file=sys.stderr)
            failed += bool(problems)
        browser.close()
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

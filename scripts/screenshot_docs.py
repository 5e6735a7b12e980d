"""Screenshot the built documentation site in headless Chromium and check what it shows.

Not part of CI (it needs Debian's ``chromium``: ``apt-get install -y chromium``). Serves
``docs/_build/html`` on 127.0.0.1, then for each page

* dumps the DOM after scripts ran (``--dump-dom``): fails when the page's text is nearly
  empty, when a maths element was not typeset by MathJax (``\\(`` or ``\\[`` left, or no
  ``mjx-container`` in it) or MathJax reported a TeX error (``mjx-merror``);
* takes a screenshot (``--screenshot``): fails when it is blank (pixel standard deviation
  or the share of non-background pixels too small).

Usage::

    python -m sphinx -W --keep-going -b html docs docs/_build/html
    python scripts/screenshot_docs.py                # -> docs/_build/screenshots/*.png
    python scripts/screenshot_docs.py --out /tmp/shots --page api/collide.symbolic.html

Exit status 0 when every page passes, 1 otherwise (one line per failure).
"""

from __future__ import annotations

import argparse
import functools
import http.server
import re
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: (page, must it hold typeset maths?)
PAGES = [
    ("index.html", False),
    ("api/generated/collide.collision.damping_parameter.html", True),
    ("api/collide.symbolic.html", True),
    ("tutorials/tut_1_scale_experiment.html", False),
    ("derivations.html", True),
    ("numerics.html", True),
]
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--virtual-time-budget=15000"]

_MATH = re.compile(r'<(span|div) class="math[^"]*"[^>]*>(.*?)</\1>', re.S)


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def _serve(folder: Path):
    handler = functools.partial(_Quiet, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def _chromium(browser: str, args: list[str], timeout: float = 90) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="collide-chromium-") as profile:
        return subprocess.run([browser, *FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=timeout)


def check_dom(html: str, needs_math: bool) -> list[str]:
    """Problems of a page's DOM after its scripts ran."""
    problems = []
    text = re.sub(r"<script.*?</script>|<style.*?</style>|<[^>]+>", " ", html, flags=re.S)
    if len(" ".join(text.split())) < 200:
        problems.append("blank page: under 200 characters of text")
    maths = _MATH.findall(html)
    raw = [m for _, m in maths if "mjx-container" not in m or "\\(" in m or "\\[" in m]
    if raw:
        problems.append(f"{len(raw)} of {len(maths)} maths elements not typeset, e.g. "
                        f"{raw[0][:80]!r}")
    if needs_math and not maths:
        problems.append("no maths on a page that should have some")
    if "<mjx-merror" in html:
        problems.append("MathJax reported a TeX error (mjx-merror)")
    return problems


def check_png(path: Path) -> tuple[list[str], dict]:
    """Problems of a screenshot (blank or nearly uniform), and its statistics."""
    import matplotlib.image as mpimg
    import numpy as np

    img = mpimg.imread(path)[..., :3]
    grey = img.mean(axis=2)
    background = np.median(grey)
    stats = {"std": float(grey.std()), "ink": float(np.mean(np.abs(grey - background) > 0.1)),
             "size": grey.shape}
    problems = []
    if stats["std"] < 0.03 or stats["ink"] < 0.01:
        problems.append(f"blank screenshot: pixel std {stats['std']:.3f}, "
                        f"{stats['ink']:.1%} of pixels differ from the background")
    return problems, stats


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--html", type=Path, default=ROOT / "docs" / "_build" / "html")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "_build" / "screenshots")
    ap.add_argument("--page", action="append", help="page to check instead of the default set "
                    "(path under --html; any maths on it must be typeset)")
    ap.add_argument("--size", default="1280,1800", help="window size W,H in pixels")
    ap.add_argument("--browser", default=shutil.which("chromium") or "chromium")
    args = ap.parse_args(argv)
    if not shutil.which(args.browser):
        print(f"screenshot_docs: error: {args.browser!r} not found (apt-get install -y chromium)",
              file=sys.stderr)
        return 2
    if not (args.html / "index.html").is_file():
        print(f"screenshot_docs: error: no site in {args.html} (build it first)", file=sys.stderr)
        return 2
    pages = [(p, False) for p in args.page] if args.page else PAGES
    args.out.mkdir(parents=True, exist_ok=True)
    server = _serve(args.html)
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    failures = 0
    try:
        for page, needs_math in pages:
            if not (args.html / page).is_file():
                print(f"FAIL {page}: no such page")
                failures += 1
                continue
            url = base + page
            dom = _chromium(args.browser, ["--dump-dom", url]).stdout
            png = args.out / (page.replace("/", "_").removesuffix(".html") + ".png")
            _chromium(args.browser, [f"--screenshot={png}", f"--window-size={args.size}", url])
            problems = check_dom(dom, needs_math)
            stats = {}
            if png.is_file():
                more, stats = check_png(png)
                problems += more
            else:
                problems.append("no screenshot written")
            n_math = len(_MATH.findall(dom))
            status = "FAIL" if problems else "ok  "
            print(f"{status} {page}: {n_math} maths elements, screenshot {png} "
                  f"(pixel std {stats.get('std', 0):.3f}, ink {stats.get('ink', 0):.1%})")
            for p in problems:
                print(f"     {p}")
            failures += bool(problems)
    finally:
        server.shutdown()
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

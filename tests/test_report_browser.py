"""The report in a real browser: headless Chromium (Debian's ``chromium``, driven by Playwright) at 1400 and
800 px. Nothing may be wider than the viewport (a wide table scrolls inside its own box), every figure loads
and every link inside the report resolves. Without Playwright or Chromium the test skips with its reason;
under CI (the CI environment variable set) it fails instead.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

WIDTHS = (1400, 800)
CHROMIUM = os.environ.get("CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"

WIDER_THAN_VIEWPORT = """() => {
  const w = document.documentElement.clientWidth;
  return [...document.querySelectorAll('body *')]
    .filter(e => !e.closest('.scroll') || e.classList.contains('scroll'))
    .filter(e => e.getBoundingClientRect().right > w + 1)
    .map(e => e.tagName.toLowerCase() + (e.id ? '#' + e.id : '') + (e.className ? '.' + e.className : ''));
}"""
BROKEN_IMAGES = "() => [...document.images].filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)"
LINKS = "() => [...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href'))"
WIDEST_TABLE = """() => { let best = null, w = 0;
  document.querySelectorAll('.scroll table').forEach((t, i) => { if (t.scrollWidth > w) { w = t.scrollWidth; best = i; } });
  return best; }"""


def _playwright_or_skip():
    """Playwright's sync API, or skip (fail under CI) with the reason it cannot run here."""
    reason = None
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        reason = "playwright is not installed (pip install -e '.[test]')"
    if reason is None and not Path(CHROMIUM).is_file():
        reason = f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium)"
    if reason:
        if os.environ.get("CI"):
            pytest.fail(f"the browser test must run under CI: {reason}")
        pytest.skip(reason)
    return sync_playwright


def _unresolved(index: Path, href: str, ids: set[str]) -> str | None:
    """Why a link inside the report does not resolve (None when it does); links off the report are not checked."""
    url = urlparse(href)
    if url.scheme in ("http", "https", "mailto"):
        return None
    target = (index.parent / unquote(url.path)).resolve() if url.path else index
    if not target.is_file():
        return f"{href}: no file {target}"
    if url.fragment:
        found = ids if target == index else target.read_text(encoding="utf-8", errors="replace")
        if (url.fragment not in found) if target == index else (f'id="{url.fragment}"' not in found):
            return f"{href}: no anchor #{url.fragment}"
    return None


def check_page(index: Path, shots: Path) -> dict:
    """Open index at each width; return what does not fit, load or resolve, and write the screenshots."""
    sync_playwright = _playwright_or_skip()
    problems, widths = {}, {}
    shots.mkdir(parents=True, exist_ok=True)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", "--disable-gpu"])
        try:
            for width in WIDTHS:
                page = browser.new_page(viewport={"width": width, "height": 900})
                page.goto(index.resolve().as_uri(), wait_until="load")
                widths[width] = page.evaluate("() => document.documentElement.scrollWidth")
                ids = set(page.evaluate("() => [...document.querySelectorAll('[id]')].map(e => e.id)"))
                problems[width] = {
                    "wider than the viewport": page.evaluate(WIDER_THAN_VIEWPORT),
                    "images not loaded": page.evaluate(BROKEN_IMAGES),
                    "links not resolved": [why for h in page.evaluate(LINKS) if (why := _unresolved(index, h, ids))],
                }
                page.screenshot(path=str(shots / f"top_{width}.png"))
                widest = page.evaluate(WIDEST_TABLE)
                if widest is not None:
                    page.locator(".scroll").nth(widest).evaluate("e => e.scrollIntoView({block: 'start'})")
                    page.screenshot(path=str(shots / f"widest_table_{width}.png"))
                page.close()
        finally:
            browser.close()
    return {"scroll_widths": widths, "problems": problems}


def test_the_report_fits_loads_and_links_at_1400_and_800_px(tiny_report, tmp_path):
    result = check_page(tiny_report, Path(os.environ.get("REPORT_SCREENSHOTS", tmp_path)))
    assert result["scroll_widths"] == {w: w for w in WIDTHS}, result
    for width, found in result["problems"].items():
        assert not any(found.values()), (width, found)
    assert all((Path(os.environ.get("REPORT_SCREENSHOTS", tmp_path)) / f"top_{w}.png").is_file() for w in WIDTHS)


def test_the_checks_catch_a_page_that_overflows(tmp_path):
    """A page with a table wider than the viewport outside a scroll box, a missing image and a dead link fails."""
    page = tmp_path / "index.html"
    page.write_text("<!DOCTYPE html><html><body><table><tr>" + "<td>wide cell text</td>" * 200 + "</tr></table>"
                    "<img src='missing.png' alt='x'><a href='nowhere.html'>x</a><a href='#none'>y</a></body></html>")
    result = check_page(page, tmp_path / "shots")
    assert all(result["scroll_widths"][w] > w for w in WIDTHS)
    found = result["problems"][800]
    assert found["wider than the viewport"] and found["images not loaded"]
    assert len(found["links not resolved"]) == 2, found

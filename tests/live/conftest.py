"""Fixtures of the live-view tests: a headless Chromium (Debian's, driven by Playwright) and page helpers.

Chromium comes from the distribution (``.ci/setup`` installs ``chromium``);
Playwright only drives it (``executable_path``), it downloads nothing. The
flags are the ones this machine needs as root without a network: no sandbox,
no GPU, and none of Chromium's background connections.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM_FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def chromium_path() -> str:
    path = shutil.which("chromium") or "/usr/bin/chromium"
    if not Path(path).exists():
        pytest.fail("Chromium is not installed: run `bash .ci/setup` (it installs Debian's chromium)")
    return path


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module's tests."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_FLAGS)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1400, "height": 1000})
    pg = context.new_page()
    errors: list[str] = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.errors = errors
    yield pg
    context.close()
    assert not errors, f"the page's script failed: {errors}"


def assert_not_blank(png: bytes, min_colours: int = 8) -> np.ndarray:
    """A screenshot that shows something: many colours, no single colour covering 97% of it."""
    import cv2

    img = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and img.size, "the screenshot is not an image"
    flat = img.reshape(-1, 3)
    colours, counts = np.unique(flat[:: max(1, len(flat) // 200_000)], axis=0, return_counts=True)
    assert len(colours) >= min_colours, f"the screenshot has {len(colours)} colours"
    assert counts.max() / counts.sum() < 0.97, "the screenshot is one colour"
    return img

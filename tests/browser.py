"""Headless Chromium through WebDriver for the report test (Debian packages chromium and
chromium-driver; .ci/run installs them and sets ROADTEX_REQUIRE_BROWSER=1, so CI fails instead
of skipping when they are missing)."""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager

import pytest


def _missing(reason: str):
    if os.environ.get("ROADTEX_REQUIRE_BROWSER") == "1":
        pytest.fail(f"{reason} (ROADTEX_REQUIRE_BROWSER=1: the browser is required here)")
    pytest.skip(reason)


@contextmanager
def headless_chromium(width: int = 1400, height: int = 1000):
    """A WebDriver session of the system's Chromium, closed on exit."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _missing("selenium is not installed (pip install -r requirements.lock.txt)")
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver_bin = shutil.which("chromedriver")
    if not browser or not driver_bin:
        _missing("headless Chromium not found: apt-get install chromium chromium-driver")
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    # --no-sandbox: CI runs as root, where Chromium's sandbox refuses to start.
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                f"--window-size={width},{height}"):
        options.add_argument(arg)
    # An explicit driver path: Selenium Manager would otherwise try to download one.
    driver = webdriver.Chrome(service=Service(executable_path=driver_bin), options=options)
    try:
        yield driver
    finally:
        driver.quit()

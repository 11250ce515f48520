"""A headless Chromium for the viewer's tests, driven by Selenium with the system's chromedriver.

The browser is Debian's (``/usr/bin/chromium``, ``/usr/bin/chromedriver``; ``.ci/run`` installs
them with apt-get when they are missing). Every request the page makes is read back from the
browser's performance log, so a test can require that nothing but ``file:`` and ``data:`` URLs
were asked for; the browser also runs with its network emulated offline and a dead proxy.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--proxy-server=127.0.0.1:9", "--window-size=1280,900")


def missing() -> str | None:
    """Why the browser cannot run here (None: it can)."""
    for path in (CHROMIUM, CHROMEDRIVER):
        if not Path(path).exists():
            return (f"{path} is not installed (apt-get install chromium chromium-driver; "
                    ".ci/run does it)")
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (it is in the 'test' extra)"
    return None


class Browser:
    """One headless Chromium with a fresh profile; ``close()`` ends it and removes the
    profile."""

    def __init__(self) -> None:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service

        self.profile = tempfile.mkdtemp(prefix="viewer-chromium-")
        options = webdriver.ChromeOptions()
        options.binary_location = CHROMIUM
        for flag in FLAGS:
            options.add_argument(flag)
        options.add_argument(f"--user-data-dir={self.profile}")
        options.set_capability("goog:loggingPrefs", {"performance": "ALL", "browser": "ALL"})
        self.driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
        self.driver.execute_cdp_cmd("Network.enable", {})
        self.driver.execute_cdp_cmd("Network.emulateNetworkConditions", {
            "offline": True, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1})

    def open(self, path: str | os.PathLike[str]) -> None:
        self.requests()  # forget what came before
        self.errors()
        self.driver.get(Path(path).resolve().as_uri())

    def requests(self) -> list[str]:
        """URLs requested since the last call (read from the performance log)."""
        urls = []
        for entry in self.driver.get_log("performance"):
            message = json.loads(entry["message"])["message"]
            if message.get("method") == "Network.requestWillBeSent":
                urls.append(message["params"]["request"]["url"])
        return urls

    def errors(self) -> list[str]:
        """The console's errors since the last call."""
        return [e["message"] for e in self.driver.get_log("browser") if e["level"] == "SEVERE"]

    def close(self) -> None:
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self.profile, ignore_errors=True)


def outside_requests(urls: list[str]) -> list[str]:
    """The URLs that are neither ``file:`` nor ``data:``."""
    return [u for u in urls if not u.startswith(("file:", "data:"))]

"""The live page in a real browser, for the browser test and benchmarks/live.py: headless
Debian chromium driven by selenium through /usr/bin/chromedriver (nothing downloads a
browser or a driver, nothing calls out), and ``gaitflow live`` started on a free port.

``PAGE_PROBE`` is put into the page before its own scripts: it stamps, on the page's
clock (``performance.timeOrigin + performance.now()``, ms since the epoch, the clock
``time.time()`` reads), every image the 3D view shows (the ``load`` of its <img>), every
key pressed or released and every click, in ``window.gaitflowProbe``."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"

PAGE_PROBE = """
(function () {
  const now = () => performance.timeOrigin + performance.now();
  const probe = window.gaitflowProbe = {frames: [], keys: [], clicks: []};
  document.addEventListener("load", (e) => {
    const el = e.target;
    if (el && el.tagName === "IMG" && el.closest && el.closest("#view3d")) probe.frames.push(now());
  }, true);
  window.addEventListener("keydown", (e) => { if (!e.repeat) probe.keys.push([e.key, 1, now()]); }, true);
  window.addEventListener("keyup", (e) => probe.keys.push([e.key, 0, now()]), true);
  window.addEventListener("pointerup", (e) => probe.clicks.push([e.clientX, e.clientY, now()]), true);
})();
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def chromium(profile: Path, probe: bool = True, size=(1400, 900)):
    """Headless chromium (selenium); with ``probe`` the page carries PAGE_PROBE."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    os.environ["SE_AVOID_STATS"] = "true"
    if not (Path(CHROMIUM).exists() and Path(DRIVER).exists()):
        raise RuntimeError("install Debian's chromium and chromium-driver (apt-get install -y chromium chromium-driver)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    if probe:
        driver.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": PAGE_PROBE})
    return driver


def start_live(args: list[str], timeout: float = 120.0) -> tuple[subprocess.Popen, str]:
    """``python -m gaitflow live ARGS`` (or any command printing the page's address), once
    it has printed the address: (process, address)."""
    env = {**os.environ, "PYVISTA_OFF_SCREEN": "true"}
    cmd = args if args and args[0] == sys.executable else [sys.executable, "-m", "gaitflow", "live", *args]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    deadline = time.time() + timeout
    while time.time() < deadline:
        line = proc.stdout.readline()
        if "http://" in line:
            return proc, line[line.index("http://"):].split()[0]
        if proc.poll() is not None:
            raise RuntimeError("gaitflow live ended: " + line + proc.stdout.read())
    proc.kill()
    raise RuntimeError("gaitflow live did not announce its address")


def open_page(driver, url: str, timeout: float = 60.0) -> None:
    """Load the page and wait until the 3D view shows a first image."""
    driver.get(url)
    deadline = time.time() + timeout
    while time.time() < deadline:
        if driver.execute_script("return (window.gaitflowProbe || {frames: [0]}).frames.length") > 0 and \
                driver.find_elements("css selector", "#view3d img"):
            return
        time.sleep(0.2)
    raise RuntimeError("the 3D view showed no image")


def stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(60)
    except subprocess.TimeoutExpired:
        proc.kill()

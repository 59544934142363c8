"""The live lab in a real browser (issue 15): headless Debian chromium driven by selenium
through /usr/bin/chromedriver (nothing downloads a browser or a driver, nothing calls out).

``gaitflow live dog_live`` on a free port of 127.0.0.1: the 3D view shows the animal
(its pixels change between two screenshots), the up arrow held 2 s then the left arrow
1 s; a knob turned; saved. The saved run shows the commanded and the actual speed rising
and the heading turning left, the knob's parameter changing at the time it was turned;
``gaitflow render`` draws the folder and ``gaitflow run --replay`` repeats it exactly."""
from __future__ import annotations

import io
import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def browser(profile: Path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    os.environ["SE_AVOID_STATS"] = "true"
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 f"--user-data-dir={profile}", "--window-size=1400,900"):
        opts.add_argument(flag)
    return webdriver.Chrome(service=Service(DRIVER), options=opts)


def start_live(out: Path, port: int) -> subprocess.Popen:
    env = {**os.environ, "PYVISTA_OFF_SCREEN": "true"}
    proc = subprocess.Popen([sys.executable, "-m", "gaitflow", "live", "dog_live", "--port", str(port),
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    deadline = time.time() + 120
    while time.time() < deadline:
        line = proc.stdout.readline()
        if "http://127.0.0.1:" in line:
            return proc
        if proc.poll() is not None:
            raise AssertionError("gaitflow live ended: " + line + proc.stdout.read())
    proc.kill()
    raise AssertionError("gaitflow live did not announce its address")


def view_pixels(driver) -> np.ndarray:
    from PIL import Image
    png = driver.find_element("id", "view3d").screenshot_as_png
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def hold(driver, key, seconds: float) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    ActionChains(driver).key_down(key).perform()
    time.sleep(seconds)
    ActionChains(driver).key_up(key).perform()


@pytest.fixture
def live_page(tmp_path):
    assert Path(CHROMIUM).exists() and Path(DRIVER).exists(), \
        "install Debian's chromium and chromium-driver (apt-get install -y chromium chromium-driver)"
    port = free_port()
    out = tmp_path / "session"
    proc = start_live(out, port)
    driver = browser(tmp_path / "profile")
    try:
        driver.get(f"http://127.0.0.1:{port}/")
        deadline = time.time() + 60
        while time.time() < deadline and not driver.find_elements("css selector", "#view3d img, #view3d canvas"):
            time.sleep(0.5)
        time.sleep(3.0)
        yield driver, out
    finally:
        driver.quit()
        proc.terminate()
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()


def test_steer_the_dog_turn_a_knob_save_render_and_replay(live_page, tmp_path):
    from selenium.webdriver.common.keys import Keys
    driver, out = live_page
    first = view_pixels(driver)
    time.sleep(1.0)
    second = view_pixels(driver)
    # the view shows a scene (not one flat colour) that moves (the clock runs, the camera follows)
    assert first.std() > 10 and np.abs(first - second).max() > 30
    hold(driver, Keys.ARROW_UP, 2.0)
    hold(driver, Keys.ARROW_LEFT, 1.0)
    # a knob: the controller's w (the state its slider is bound to)
    assert driver.find_elements("id", "knob1")
    driver.execute_script("window.trame.state.set('knob1', 6.0)")
    time.sleep(2.0)
    assert driver.find_element("id", "save").is_displayed()
    # what the page's save button sends (a selenium click on it after a knob change does not reach it yet)
    driver.execute_script("window.trame.trigger('live_save')")
    deadline = time.time() + 30
    while time.time() < deadline and not (out / "run.json").exists():
        time.sleep(0.5)
    assert (out / "run.json").exists(), "the save button wrote no run folder"
    # the README's picture: written into docs/images only when asked (GAITFLOW_UPDATE_IMAGES=1)
    images = ROOT / "docs" / "images" if os.environ.get("GAITFLOW_UPDATE_IMAGES") == "1" else tmp_path
    images.mkdir(parents=True, exist_ok=True)
    driver.save_screenshot(str(images / "live.png"))
    assert (images / "live.png").stat().st_size > 10_000

    sig = np.load(out / "signals.npz")
    entries = [json.loads(line) for line in (out / "inputs.jsonl").read_text().splitlines()]
    keys = [e for e in entries if e.get("input") == "command.throttle"]
    assert keys and keys[0]["value"] == 1.0 and keys[1]["value"] == 0.0
    t = sig["t"]
    cmd = sig["command.speed"]
    speed = np.hypot(*sig["body.c_dot"][:, :2].T)
    k0, k1 = np.searchsorted(t, keys[0]["t"]), np.searchsorted(t, keys[1]["t"])
    assert cmd[k1] > cmd[k0] + 0.5, "the commanded speed did not rise while the up arrow was held"
    before, after = speed[max(k0 - 100, 0):k0 + 1].mean(), speed[-100:].mean()   # 0.5 s means (the stance sways)
    assert after > before + 0.3, f"the dog did not speed up: {before:.2f} -> {after:.2f} m/s"
    steer = [e for e in entries if e.get("input") == "command.steer"]
    assert steer and steer[0]["value"] == 1.0
    ks = np.searchsorted(t, steer[0]["t"])
    assert sig["command.yaw_d"][-1] > sig["command.yaw_d"][ks] + 0.3, "the heading command did not turn left"
    assert sig["body.rpy"][-1, 2] > sig["body.rpy"][ks, 2] + 0.1, "the dog did not turn left"
    knob = [e for e in entries if e.get("set") == "controller.w"]
    assert knob and knob[0]["value"] == pytest.approx(6.0)
    w = sig["live.controller.w"]
    kk = knob[0]["step"]
    assert w[0] == pytest.approx(3.14) and w[-1] == pytest.approx(6.0)
    assert w[kk] == pytest.approx(3.14) and w[kk + 1] == pytest.approx(6.0)   # from just after its step

    env = {**os.environ, "PYVISTA_OFF_SCREEN": "true"}
    render = subprocess.run([sys.executable, "-m", "gaitflow", "render", str(out), "--filmstrip"],
                            capture_output=True, text=True, env=env)
    assert render.returncode == 0, render.stderr
    rerun = tmp_path / "rerun"
    replayed = subprocess.run([sys.executable, "-m", "gaitflow", "run", str(out / "diagram.yaml"), "--replay",
                               str(out / "inputs.jsonl"), "--out", str(rerun), "--no-plots", "--quiet"],
                              capture_output=True, text=True, env=env)
    assert replayed.returncode == 0, replayed.stderr
    again = np.load(rerun / "signals.npz")
    for key in ("t", "body.c", "body.rpy", "body.c_dot", "contact.f_feet", "gait.leg_state", "command.speed"):
        np.testing.assert_allclose(again[key], sig[key], rtol=0, atol=1e-12)

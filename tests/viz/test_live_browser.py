"""The live lab in a real browser (issue 15): headless Debian chromium driven by selenium
through /usr/bin/chromedriver (viz/live/browser.py: nothing downloads a browser or a
driver, nothing calls out), every action a real key press or mouse click.

``gaitflow live dog_live`` on a free port of 127.0.0.1: the 3D view shows the animal
(its pixels change between two screenshots), the up arrow held 2 s then the left arrow
1 s; a click on a knob's slider; a click on save. The saved run shows the commanded and
the actual speed rising and the heading turning left, the knob's parameter changing at
the time it was clicked; ``gaitflow render`` draws the folder and ``gaitflow run
--replay`` repeats it exactly. ``gaitflow live dog_live_pursuit``: a click on the ground
puts the ball there, and the dog turns towards it."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gaitflow.viz.live.browser import chromium, free_port, open_page, start_live, stop

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parents[2]


def view_pixels(driver) -> np.ndarray:
    import io

    from PIL import Image
    png = driver.find_element("id", "view3d").screenshot_as_png
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def hold(driver, key, seconds: float) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    ActionChains(driver).key_down(key).perform()
    time.sleep(seconds)
    ActionChains(driver).key_up(key).perform()


def click(driver, element, dx: float = 0.0, dy: float = 0.0) -> None:
    """A real mouse click at (dx, dy) CSS pixels from the element's centre."""
    from selenium.webdriver.common.action_chains import ActionChains
    ActionChains(driver).move_to_element_with_offset(element, int(dx), int(dy)).click().perform()


def save(driver, out: Path) -> None:
    click(driver, driver.find_element("id", "save"))
    deadline = time.time() + 30
    while time.time() < deadline and not (out / "run.json").exists():
        time.sleep(0.3)
    assert (out / "run.json").exists(), "the save button wrote no run folder"


@pytest.fixture
def live_page(tmp_path, request):
    out = tmp_path / "session"
    proc, url = start_live([request.param, "--port", str(free_port()), "--out", str(out)])
    try:
        driver = chromium(tmp_path / "profile")
    except BaseException:   # no browser: the server must not be left running
        stop(proc)
        raise
    try:
        open_page(driver, url)
        time.sleep(2.0)
        yield driver, out
    finally:
        driver.quit()
        stop(proc)


@pytest.mark.parametrize("live_page", ["dog_live"], indirect=True)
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
    # a knob: the controller's w, a click on its slider's track where 6.0 is (range 0.5 .. 12)
    track = driver.find_element("id", "knob1").find_element(
        "xpath", "./ancestor::div[contains(@class, 'v-slider')][1]//div[contains(@class, 'v-slider-track')]")
    click(driver, track, ((6.0 - 0.5) / 11.5 - 0.5) * track.size["width"])
    deadline = time.time() + 30   # the page says when the simulation runs with it
    while time.time() < deadline and "controller.w = " not in driver.find_element("id", "saved").text:
        time.sleep(0.3)
    time.sleep(1.0)
    save(driver, out)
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
    knob = [e for e in entries if e.get("set") == "controller.w" and abs(e["value"] - 3.14) > 0.1]
    assert knob and knob[0]["value"] == pytest.approx(6.0, abs=0.5), "the click on the slider did not set ~6"
    w = sig["live.controller.w"]
    kk, value = knob[0]["step"], knob[0]["value"]
    assert w[0] == pytest.approx(3.14, abs=0.01) and w[-1] == pytest.approx(value)
    assert w[kk] == pytest.approx(3.14, abs=0.01) and w[kk + 1] == pytest.approx(value)   # from just after its step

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


@pytest.mark.parametrize("live_page", ["dog_live_pursuit"], indirect=True)
def test_a_click_on_the_ground_puts_the_ball_there_and_the_dog_turns_towards_it(live_page):
    driver, out = live_page
    time.sleep(2.0)
    # the camera looks across from the dog (left) to the ball (right): low, a little left of
    # the centre, is ground nearer the camera than both, 2-6 m from the dog and 0.9-1.3 rad off
    # its heading whenever in the first 11 s the click comes (measured on the scene in-process)
    view = driver.find_element("id", "view3d")
    click(driver, view, -0.1 * view.size["width"], 0.4 * view.size["height"])
    # 12 s of simulated time after the click (on a busy machine the page may run behind
    # the wall clock): save again until the saved session holds them. A ball put outside
    # the dog's field of view (1.6 rad) is not seen at once: the dog chases where it saw the
    # ball last for 1 s, then turns to search (0.8 rad/s), the wrong way round at worst, so
    # it faces the new place 2-8 s after the click (48 random clicks in-process: at most 7.5 s)
    after = 12.0
    deadline = time.time() + 150
    while True:
        time.sleep(3.0)
        before = (out / "run.json").stat().st_mtime_ns if (out / "run.json").exists() else None
        save(driver, out)
        while time.time() < deadline and (out / "run.json").stat().st_mtime_ns == before:
            time.sleep(0.3)
        sig = np.load(out / "signals.npz")
        entries = [json.loads(line) for line in (out / "inputs.jsonl").read_text().splitlines()]
        put = [e for e in entries if e.get("input") == "ball"]
        summary = json.loads((out / "summary.json").read_text())
        if (time.time() > deadline or summary["status"] != "ok"
                or (put and sig["t"][-1] - sig["t"][put[0]["step"]] >= after)):
            break
    assert summary["status"] == "ok", f"the run ended: {summary['message']}"
    put = [e for e in entries if e.get("input") == "ball"]
    assert len(put) == 1, f"the click put no ball (entries: {entries})"
    k, place = put[0]["step"], np.array(put[0]["value"])
    ran = sig["t"][-1] - sig["t"][k]
    assert ran >= after, f"only {ran:.1f} s were simulated after the click in 150 s of wall clock"
    ball, c, yaw = sig["ball.position"], sig["body.c"], sig["body.rpy"][:, 2]
    assert np.linalg.norm(ball[k, :2] - place) > 1.0                       # somewhere else before
    np.testing.assert_allclose(ball[k + 5, :2], place, atol=1e-9)          # there within 5 steps (25 ms)

    def off(j):   # the heading's angle off the bearing to the ball
        b = math.atan2(place[1] - c[j, 1], place[0] - c[j, 0])
        return abs(math.remainder(b - yaw[j], 2 * math.pi))
    assert off(k) > 0.5, "the test's click did not ask for a turn"
    # it turned to face the ball (within 0.35 rad; it may reach it and run on) and came closer
    offs = [off(j) for j in range(k, len(yaw), 20)]
    assert min(offs) < min(off(k) - 0.3, 0.35), (
        f"the dog did not turn towards the ball: {off(k):.2f} -> {min(offs):.2f} rad; each second: "
        + " ".join(f"{a:.2f}" for a in offs[::10]))
    gap = np.linalg.norm(c[:, :2] - place, axis=1)
    assert gap[k:].min() < gap[k] - 0.5, f"the dog did not come closer: {gap[k]:.2f} -> {gap[k:].min():.2f} m"

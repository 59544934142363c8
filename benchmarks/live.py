"""The live lab with the page open: does the simulation keep up, how many frames does the
page show, how soon does a key or a click act (issue 15).

    python benchmarks/live.py [--diagram dog_live --diagram dog_live_pursuit] [--seconds 15]
                              [--repeats 3] [--fps 24]

Each run starts ``gaitflow live DIAGRAM`` (in a process of its own, the simulation's
slices stamped with the wall clock: ``--serve`` below), opens the page in headless
Debian chromium (viz/live/browser.py, as the browser test) and, for ``--seconds`` of
wall time, drives it with real key presses and clicks (selenium):

* dog_live: the up arrow held 2.5 s, then the left and right arrows alternately, 0.35 s
  each, 0.5 s apart;
* a pursuit: a click on the ground every 2 s, at changing places (the ball goes there).

Then it presses the page's save button and measures, from what the page saw and what the
session saved:

* sim/wall: simulated time over wall time across the window (1x: 1.0; goal >= 0.98);
* frames/s: images the page's 3D view loaded (its <img>'s load events, counted in the
  page), over the window (goal >= 20);
* CPU a frame: the frame process's CPU time (viz/live/frames.py: pose, render, JPEG) per
  frame it drew; and the server's main thread's share (simulation, web socket);
* latency: from the key event (or the click's pointerup) in the page, on the page's
  clock, to the wall time of the slice in which the command's output changed: the user
  command's ``yaw_rate_d`` for a steer key, the ball's position for a click (median and
  p95 over the events; goal < 100 ms). The page's clock and ``time.time()`` are the
  same clock (both read the system time; the offset is printed).

Medians over ``--repeats`` runs; the server's CPU share and the machine's load average
are printed beside them (2 cores shared: the figures depend on what else runs).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

GOALS = {"ratio": 0.98, "fps": 20.0, "latency_ms": 100.0}
SLICES = "slices.json"


# ---- the server side: gaitflow live with its slices stamped -----------------------------------

def _cpu_of(pid: int) -> float:
    """A process's CPU time (user + system, s) from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def serve(diagram: str, out: Path, port: int, fps: float) -> int:
    """``gaitflow live`` with every slice of simulation recorded (wall time, step, CPU
    time) and every frame drawn (wall time, the frame process's CPU time), written to
    ``out/../slices.json`` on save."""
    import multiprocessing
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.viz.live import app

    app.FPS = fps

    class StampedLab(app.LiveLab):
        def tick(self, *a, **kw):
            n = self.session.n
            super().tick(*a, **kw)
            if self.session.n != n:
                self.slices.append((time.time(), self.session.n, time.process_time(), time.thread_time()))

        def drawn(self, number, shot):
            super().drawn(number, shot)
            pids = [p.pid for p in multiprocessing.active_children()]
            self.rendered.append((time.time(), sum(_cpu_of(pid) for pid in pids)))

        def reset(self):
            super().reset()
            self.slices = []
            self.rendered = getattr(self, "rendered", [])

        def save(self):
            path = super().save()
            (out.parent / SLICES).write_text(json.dumps({"slices": self.slices, "rendered": self.rendered,
                                                         "h": self.session.h}))
            return path

    lab = StampedLab(load_diagram(diagram), out)
    app.serve(lab, port=port, announce=lambda text: print(text, flush=True))
    return 0


# ---- the client side ------------------------------------------------------------------------

def drive_walk(driver, seconds: float) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys
    end = time.time() + seconds
    ActionChains(driver).key_down(Keys.ARROW_UP).perform()
    time.sleep(2.5)
    ActionChains(driver).key_up(Keys.ARROW_UP).perform()
    keys = (Keys.ARROW_LEFT, Keys.ARROW_RIGHT)
    k = 0
    while time.time() + 0.9 < end:
        ActionChains(driver).key_down(keys[k % 2]).perform()
        time.sleep(0.35)
        ActionChains(driver).key_up(keys[k % 2]).perform()
        time.sleep(0.5)
        k += 1
    time.sleep(max(0.0, end - time.time()))


#: where the pursuit's clicks go, from the view's centre (CSS pixels): the ground in front
CLICKS = ((-160, 110), (170, 90), (0, 150), (-60, 60), (120, 170), (-200, 160), (60, 80))


def drive_pursuit(driver, seconds: float) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    view = driver.find_element("id", "view3d")
    end = time.time() + seconds
    k = 0
    while time.time() + 2.0 <= end:
        dx, dy = CLICKS[k % len(CLICKS)]
        ActionChains(driver).move_to_element_with_offset(view, dx, dy).click().perform()
        k += 1
        time.sleep(2.0)
    time.sleep(max(0.0, end - time.time()))


def effect_latencies(events: list, entries: list[dict], name: str, signal: np.ndarray,
                     slices: np.ndarray, log_every: int) -> list[float]:
    """For each page event (its time, ms) and the input entry it made (in order): the
    wall time of the slice in which ``signal`` first changed after the entry's step,
    minus the event's time (s)."""
    mine = [e for e in entries if e.get("input") == name]
    out = []
    for when, entry in zip(events, mine):
        row = entry["step"] // log_every
        flat = signal.reshape(len(signal), -1)
        changed = np.flatnonzero(np.any(np.abs(flat[row + 1:] - flat[row]) > 1e-9, axis=1))
        if not len(changed):
            continue
        step = (row + 1 + int(changed[0])) * log_every
        k = int(np.searchsorted(slices[:, 1], step))
        if k < len(slices):
            out.append(slices[k, 0] - when / 1000.0)
    return out


def one_run(diagram: str, seconds: float, fps: float, tmp: Path) -> dict:
    from selenium.webdriver.common.action_chains import ActionChains

    from gaitflow.viz.live.browser import chromium, free_port, open_page, start_live, stop
    out = tmp / "session"
    proc, url = start_live([sys.executable, __file__, "--serve", diagram, "--out", str(out),
                            "--port", str(free_port()), "--fps", str(fps)])
    try:
        driver = chromium(tmp / "profile")
    except BaseException:   # no browser: the server must not be left running
        stop(proc)
        raise
    try:
        open_page(driver, url)
        time.sleep(3.0)
        offset = []
        for _ in range(3):
            a = time.time()
            page = driver.execute_script("return performance.timeOrigin + performance.now()") / 1000.0
            offset.append(page - 0.5 * (a + time.time()))
        load0 = os.getloadavg()[0]
        t0 = time.time()
        (drive_pursuit if "pursuit" in diagram else drive_walk)(driver, seconds)
        t1 = time.time()
        probe = driver.execute_script("return window.gaitflowProbe")
        ActionChains(driver).move_to_element(driver.find_element("id", "save")).click().perform()
        deadline = time.time() + 60
        while time.time() < deadline and not ((out / "run.json").exists() and (tmp / SLICES).exists()):
            time.sleep(0.3)
        load1 = os.getloadavg()[0]
    finally:
        driver.quit()
        stop(proc)
    stamped = json.loads((tmp / SLICES).read_text())
    slices = np.array(stamped["slices"])
    h = stamped["h"]
    n0, n1 = np.interp([t0, t1], slices[:, 0], slices[:, 1])
    c0, c1 = np.interp([t0, t1], slices[:, 0], slices[:, 2])
    m0, m1 = np.interp([t0, t1], slices[:, 0], slices[:, 3])      # the main thread's: the simulation, the web
    drawn = np.array(stamped["rendered"])
    rendered = int(np.sum((drawn[:, 0] >= t0) & (drawn[:, 0] <= t1)))
    f0, f1 = np.interp([t0, t1], drawn[:, 0], drawn[:, 1])        # the frame process's CPU
    frames = [f for f in probe["frames"] if t0 * 1000 <= f <= t1 * 1000]
    sig = np.load(out / "signals.npz")
    entries = [json.loads(line) for line in (out / "inputs.jsonl").read_text().splitlines()]
    log_every = json.loads((out / "summary.json").read_text()).get("settings", {}).get("log_every", 1)
    if "pursuit" in diagram:
        events = [c[2] for c in probe["clicks"]]
        lat = effect_latencies(events, entries, "ball", sig["ball.position"], slices, log_every)
        n_events = len(events)
    else:
        events = [k[2] for k in probe["keys"] if k[0] in ("ArrowLeft", "ArrowRight")]
        lat = effect_latencies(events, entries, "command.steer", sig["command.yaw_rate_d"], slices, log_every)
        n_events = len(events)
    return {"ratio": (n1 - n0) * h / (t1 - t0), "fps": len(frames) / (t1 - t0), "latency": lat, "events": n_events,
            "cpu": ((c1 - c0) + (f1 - f0)) / (t1 - t0), "rendered": rendered,   # the server and its frame process
            "frame_ms": 1000 * (f1 - f0) / max(rendered, 1), "main": (m1 - m0) / (t1 - t0),
            "frames_cpu": (f1 - f0) / (t1 - t0),
            "offset_ms": 1000 * statistics.median(offset),
            "load": 0.5 * (load0 + load1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--diagram", action="append", help="a live diagram (default: dog_live and dog_live_pursuit)")
    ap.add_argument("--seconds", type=float, default=15.0, help="wall time driven per run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--fps", type=float, default=24.0, help="frames the server sends at most, per second")
    ap.add_argument("--serve", help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    ap.add_argument("--port", type=int, default=0, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.serve:
        return serve(args.serve, Path(args.out), args.port, args.fps)
    diagrams = args.diagram or ["dog_live", "dog_live_pursuit"]
    print(f"live lab, page open in headless chromium, {args.seconds:g} s driven a run, median of {args.repeats}; "
          f"{os.cpu_count()} CPUs, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"{'diagram':18s} {'sim/wall':>8s} {'frames/s':>8s} {'latency ms':>17s} {'events':>6s} "
          f"{'server CPU':>10s} {'load':>5s}")
    print(f"{'':18s} {'':>8s} {'':>8s} {'median':>8s} {'p95':>8s}")
    ok = True
    for diagram in diagrams:
        runs = []
        for _ in range(args.repeats):
            with tempfile.TemporaryDirectory() as tmp:
                runs.append(one_run(diagram, args.seconds, args.fps, Path(tmp)))
        ratio = statistics.median(r["ratio"] for r in runs)
        fps = statistics.median(r["fps"] for r in runs)
        lat = [x for r in runs for x in r["latency"]]
        med = 1000 * float(np.median(lat)) if lat else float("nan")
        p95 = 1000 * float(np.percentile(lat, 95)) if lat else float("nan")
        events = sum(r["events"] for r in runs)
        print(f"{diagram:18s} {ratio:8.3f} {fps:8.1f} {med:8.1f} {p95:8.1f} {len(lat):3d}/{events:<3d}"
              f"{100 * statistics.median(r['cpu'] for r in runs):9.0f} % {statistics.median(r['load'] for r in runs):5.2f}")
        each = {key: " ".join(fmt.format(r[key]) for r in runs)
                for key, fmt in (("ratio", "{:.3f}"), ("fps", "{:.1f}"), ("offset_ms", "{:+.1f}"), ("rendered", "{}"),
                                 ("frame_ms", "{:.0f}"), ("main", "{:.2f}"), ("frames_cpu", "{:.2f}"))}
        print(f"{'':18s} runs: sim/wall {each['ratio']}, frames/s {each['fps']}, frames rendered {each['rendered']}, "
              f"CPU a frame {each['frame_ms']} ms, frame process {each['frames_cpu']} cores, "
              f"main thread (simulation, web) {each['main']} cores, "
              f"page clock - time.time() {each['offset_ms']} ms")
        ok &= ratio >= GOALS["ratio"] and fps >= GOALS["fps"] and p95 < GOALS["latency_ms"] and len(lat) > 0
    print(f"goals: sim/wall >= {GOALS['ratio']}, frames/s >= {GOALS['fps']:g}, latency median and p95 < "
          f"{GOALS['latency_ms']:g} ms: {'met' if ok else 'NOT met'}; "
          f"load average at the end {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

"""Camera vision against geometric vision: real-time factor of the chase, and the sensor's
cost per frame, side by side.

    PYVISTA_OFF_SCREEN=true python benchmarks/vision.py                 # 20 s chases, 3 repeats
    PYVISTA_OFF_SCREEN=true python benchmarks/vision.py --duration 60   # the issue's 60 s figure

Each repeat runs ``dog_pursuit`` (vision.GeometricVision) and ``dog_pursuit_camera``
(vision.CameraVision) one after the other, so other load on the machine falls on both
alike; the real-time factor is simulated seconds per CPU second of this process
(time.process_time: the renderer's threads count), medians of the repeats, with wall
time beside. The sensors alone: each measures the poses recorded in the geometric run
(head, gaze, ball at every sample) in a fresh scene, CPU ms per frame. The catches of
both chases are printed: the camera's must be within 1 of the geometric sensor's.

Goal (issue 16): dog_pursuit_camera at 5x real time or more. Exit status 1 when it is
not met or the catches differ by more than one.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

import numpy as np  # noqa: E402
from machine import load_line  # noqa: E402

from gaitflow.blocks.framework.block import BlockState  # noqa: E402
from gaitflow.diagrams.model.loader import load_diagram  # noqa: E402
from gaitflow.solvers.simulate import simulate  # noqa: E402

GOAL = 5.0


def chase(name: str, duration: float):
    diagram = load_diagram(name, duration=duration)
    c0, w0 = time.process_time(), time.perf_counter()
    result = simulate(diagram, progress=False)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    assert result.status == "ok", result.message
    return result, duration / cpu, duration / wall


def sensor_ms(block, result, every: int) -> float:
    """CPU ms per measure() over the poses the run recorded, in a scene of its own."""
    state = BlockState(None, block.make_cache(), np.random.default_rng(0))
    block.measure(0.0, result["head.head_position"][0], result["head.gaze"][0], result["ball.position"][0], state)
    idx = range(0, len(result.t), every)
    c0 = time.process_time()
    for i in idx:
        block.measure(result.t[i], result["head.head_position"][i], result["head.gaze"][i],
                      result["ball.position"][i], state)
    return 1000 * (time.process_time() - c0) / len(idx)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per chase")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"dog_pursuit vs dog_pursuit_camera, {args.duration:g} s simulated, {args.repeats} repeat(s); {load_line()}")
    figures: dict[str, dict[str, list]] = {k: {"cpu": [], "wall": [], "ms": [], "catches": []}
                                          for k in ("geometric", "camera")}
    for i in range(args.repeats):
        geo, geo_cpu, geo_wall = chase("dog_pursuit", args.duration)
        cam, cam_cpu, cam_wall = chase("dog_pursuit_camera", args.duration)
        every = max(1, int(round(cam.diagram.blocks["vision"].p.period / cam.settings["step"])))
        for key, result, cpu, wall in (("geometric", geo, geo_cpu, geo_wall), ("camera", cam, cam_cpu, cam_wall)):
            f = figures[key]
            f["cpu"].append(cpu)
            f["wall"].append(wall)
            f["catches"].append(result.metrics["catches"])
            f["ms"].append(sensor_ms(result.diagram.blocks["vision"], geo, every))
        print(f"  repeat {i + 1}: geometric {geo_cpu:5.1f}x (wall {geo_wall:5.1f}x), camera {cam_cpu:5.1f}x "
              f"(wall {cam_wall:5.1f}x); catches {figures['geometric']['catches'][-1]} / "
              f"{figures['camera']['catches'][-1]}; sensor {figures['geometric']['ms'][-1]:.3f} / "
              f"{figures['camera']['ms'][-1]:.3f} ms a frame; {load_line()}", flush=True)
    med = {k: {m: statistics.median(v[m]) for m in ("cpu", "wall", "ms")} for k, v in figures.items()}
    print("medians:")
    for key in ("geometric", "camera"):
        m = med[key]
        print(f"  {key:9s} real time x{m['cpu']:6.1f} (CPU)  x{m['wall']:6.1f} (wall)   "
              f"sensor {m['ms']:7.3f} ms a frame   catches {figures[key]['catches']}")
    ratio = med["geometric"]["cpu"] / med["camera"]["cpu"]
    same = all(abs(a - b) <= 1 for a, b in zip(figures["geometric"]["catches"], figures["camera"]["catches"]))
    met = med["camera"]["cpu"] >= GOAL
    print(f"camera vision: {med['camera']['cpu']:.1f}x real time (goal >= {GOAL:g}x: {'met' if met else 'NOT met'}); "
          f"the chase {ratio:.2f}x slower than with geometric vision; catches within 1: {'yes' if same else 'NO'}")
    print(f"after: {load_line()}")
    return 0 if met and same else 1


if __name__ == "__main__":
    sys.exit(main())

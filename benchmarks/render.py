"""Rendering speed of the 3D scene: frames per second at 640x480, off-screen.

    python benchmarks/render.py [--diagram dog_pursuit] [--duration 20] [--frames 150]
                                [--size 640x480] [--fps 30] [--antialias]

Simulates the diagram once (not timed), then times, on the saved run:

* scene set-up (terrain mesh and texture, the animal's meshes, first render);
* frames: pose + render + read back, at evenly spaced times over the run;
* the whole video: ``write_video`` to MP4 (render + H.264 encoding) for ``--frames``
  frames, and the projected time of the full video, ``duration * fps`` frames.

Goal (issue: seeing it): a 20 s pursuit at 30 fps (600 frames) renders in under 2 minutes.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

import numpy as np  # noqa: E402

from gaitflow.diagrams.model.loader import load_diagram  # noqa: E402
from gaitflow.solvers.simulate import simulate  # noqa: E402
from gaitflow.viz.recording import load_recording  # noqa: E402
from gaitflow.viz.scene import Scene  # noqa: E402
from gaitflow.viz.video import frame_times, parse_size, write_video  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--diagram", default="dog_pursuit")
    ap.add_argument("--duration", type=float, default=20.0, help="simulated time [s]")
    ap.add_argument("--frames", type=int, default=150, help="frames to time")
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--antialias", action="store_true")
    args = ap.parse_args(argv)
    size = parse_size(args.size)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        result = simulate(load_diagram(args.diagram, duration=args.duration), progress=False)
        result.save(tmp / "run")
        print(f"{args.diagram}: {args.duration:g} s simulated in {time.perf_counter() - t0:.1f} s ({result.status})")
        rec = load_recording(tmp / "run")

        t0 = time.perf_counter()
        scene = Scene(rec, size=size, antialias=args.antialias)
        scene.frame(float(rec.t[0]))
        setup = time.perf_counter() - t0
        times = np.linspace(rec.t[0], rec.t[-1], args.frames)
        t0 = time.perf_counter()
        for t in times:
            scene.frame(float(t))
        render = (time.perf_counter() - t0) / args.frames
        scene.close()

        end = float(rec.t[0]) + (args.frames - 1) / args.fps
        n = len(frame_times(rec, args.fps, None, end))
        t0 = time.perf_counter()
        write_video(rec, tmp / "v.mp4", fps=args.fps, size=size, end=end, antialias=args.antialias, progress=False)
        video = time.perf_counter() - t0
        per_frame = (video - setup) / n
        total_frames = int(args.duration * args.fps) + 1
        projected = setup + per_frame * total_frames
    print(f"size {size[0]}x{size[1]}, anti-aliasing {'on' if args.antialias else 'off'}, "
          f"terrain step {getattr(scene, 'terrain_step', float('nan')):.2f} m")
    print(f"  scene set-up       {setup:6.2f} s")
    print(f"  render only        {1.0 / render:6.1f} frames/s  ({1000 * render:.0f} ms a frame)")
    print(f"  MP4 (render+encode){n / max(video - setup, 1e-9):6.1f} frames/s  ({n} frames in {video:.1f} s)")
    print(f"  projected: {args.duration:g} s at {args.fps:g} fps = {total_frames} frames in {projected:.0f} s"
          f"  (goal: under 120 s)")
    return 0 if projected < 120 else 1


if __name__ == "__main__":
    sys.exit(main())

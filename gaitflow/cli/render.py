"""The pictures' part of the command line (wired in gaitflow/cli/main.py):

    gaitflow run FILE --video --plots       # simulate, then video.mp4, filmstrip.png, plots/
    gaitflow render RUN_DIR                 # the same from a saved run, without simulating
    gaitflow render RUN_DIR --interactive   # a window with play/pause and a time slider
    gaitflow graph FILE                     # the block diagram as diagram.svg and diagram.png

Errors are GaitflowErrors (the caller prints them and exits 2).
"""
from __future__ import annotations

import argparse
from pathlib import Path

from gaitflow.blocks.framework.errors import GaitflowError


def _add_picture_options(p: argparse.ArgumentParser) -> None:
    from gaitflow.viz.scene import OVERLAYS, VIEWS
    p.add_argument("--fps", type=float, default=30.0, help="video frame rate (default 30)")
    p.add_argument("--size", default="640x480", metavar="WxH", help="video frame size (default 640x480)")
    p.add_argument("--start", type=float, help="video from this time [s] (default: the run's start)")
    p.add_argument("--end", type=float, help="video up to this time [s] (default: the run's end)")
    p.add_argument("--view", choices=list(VIEWS),
                   help="where the camera stands (default: follow in a video, side in a filmstrip)")
    p.add_argument("--overlays", metavar="LIST",
                   help=f"comma list of {', '.join(OVERLAYS)}, or none (default: all in a video; "
                        "support and forces in a filmstrip)")
    p.add_argument("--antialias", action="store_true", help="smooth edges in the video (about 4x slower)")
    p.add_argument("--filmstrip-frames", type=int, default=5, metavar="N", help="snapshots in the filmstrip (default 5)")
    p.add_argument("--filmstrip-size", default="320x260", metavar="WxH", help="size of one snapshot (default 320x260)")
    p.add_argument("--plot-format", default="png,svg", metavar="LIST", help="plot formats (default png,svg)")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bar (default: when stderr is a terminal)")


def add_run_options(run: argparse.ArgumentParser) -> None:
    """--video, --gif, --plots and the picture options, for ``gaitflow run``."""
    run.add_argument("--video", action="store_true", help="also write video.mp4 and filmstrip.png of the run")
    run.add_argument("--gif", action="store_true", help="also write video.gif")
    run.add_argument("--plots", nargs="?", const="all", metavar="LIST",
                     help="also write the run's figures to plots/ (all, or a comma list; see gaitflow render -h)")
    _add_picture_options(run)


def add_parsers(sub) -> None:
    """The ``render`` and ``graph`` subcommands."""
    from gaitflow.viz.plots import FIGURES
    r = sub.add_parser("render", help="video, filmstrip and plots of a saved run (no new simulation)",
                       description="Pictures of a run folder that `gaitflow run` wrote. With none of --video, --gif, "
                                   "--filmstrip, --plots: video.mp4, filmstrip.png and every plot.")
    r.add_argument("run_dir", help="folder with signals.npz, summary.json, diagram.yaml")
    r.add_argument("--out", help="folder to write to (default: the run folder)")
    r.add_argument("--video", action="store_true", help="video.mp4")
    r.add_argument("--gif", action="store_true", help="video.gif")
    r.add_argument("--filmstrip", action="store_true", help="filmstrip.png: snapshots over one stride (Figure 5)")
    r.add_argument("--interactive", action="store_true", help="a window with play/pause and a time slider (needs a display)")
    r.add_argument("--filmstrip-time", type=float, metavar="T", help="start the stride at the first touch-down after T")
    r.add_argument("--plots", nargs="?", const="all", metavar="LIST",
                   help=f"plots to plots/: all (default) or a comma list of {', '.join(FIGURES)}")
    _add_picture_options(r)

    g = sub.add_parser("graph", help="draw a diagram's blocks and connections (SVG and PNG)")
    g.add_argument("file", help="diagram YAML file (or the name of a shipped diagram), or a run's diagram.yaml")
    g.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    g.add_argument("--out", help="output folder (default runs/<diagram name>)")
    g.add_argument("--format", default="svg,png", metavar="LIST", help="formats (default svg,png)")


def _split(text: str | None) -> list[str]:
    return [s.strip() for s in str(text or "").split(",") if s.strip()]


def _overlays(text: str | None) -> tuple[str, ...]:
    """The overlays a --overlays text names (None: all of them)."""
    from gaitflow.viz.scene import OVERLAYS
    if text is None:
        return tuple(OVERLAYS)
    items = _split(text)
    if items == ["none"]:
        return ()
    bad = [o for o in items if o not in OVERLAYS]
    if bad:
        raise GaitflowError(f"--overlays: unknown overlay {bad[0]!r}", hint=f"any of {', '.join(OVERLAYS)}, or none")
    return tuple(items)


def pictures(args, run_dir: Path, out: Path, video: bool, gif: bool, filmstrip: bool, plots: str | None,
             committed: bool = True, everything: bool = False) -> list[Path]:
    """Write the pictures asked for into ``out`` (an existing folder); returns the files
    written. ``everything``: render's default (no picture named), where a run without an
    animal gets its plots only instead of an error."""
    from gaitflow.viz.recording import load_recording
    from gaitflow.viz.video import parse_size, write_filmstrip, write_video
    rec = load_recording(run_dir, committed)
    size = parse_size(args.size)
    overlays = _overlays(args.overlays) if args.overlays is not None else None
    written: list[Path] = []
    if (video or gif or filmstrip) and rec.creature is None:
        if not everything:
            raise GaitflowError(f"{run_dir}: no animal to draw (the diagram has no gait.GaitController)",
                                hint="plots still work: --plots")
        video = gif = filmstrip = False          # render's default: the plots there are
    common = dict(fps=args.fps, start=args.start, end=args.end, overlays=_overlays(args.overlays),
                  view=args.view or "follow",
                  antialias=args.antialias, progress=args.progress)
    if video:
        written.append(write_video(rec, out / "video.mp4", size=size, **common))
    if gif:
        written.append(write_video(rec, out / "video.gif", size=size, **common))
    if filmstrip:
        strip = {k: v for k, v in (("view", args.view), ("overlays", overlays)) if v is not None}
        written.append(write_filmstrip(rec, out / "filmstrip.png", n=args.filmstrip_frames,
                                       t0=getattr(args, "filmstrip_time", None), size=parse_size(args.filmstrip_size),
                                       **strip))
    if plots:
        from gaitflow.viz.plots import plot_run
        which = None if plots == "all" else _split(plots)
        written += plot_run(rec, out / "plots", which=which, formats=tuple(_split(args.plot_format)))
    return written


def after_run(args, folder: Path) -> list[Path]:
    """What ``gaitflow run`` writes beyond the signals plot: --video, --gif, --plots, into
    the run's folder before it is committed."""
    if not (args.video or args.gif or args.plots):
        return []
    return pictures(args, folder, folder, video=args.video, gif=args.gif, filmstrip=args.video, plots=args.plots,
                    committed=False)


def render(args) -> int:
    from gaitflow.solvers.output import RunFolder, check_out
    from gaitflow.viz.recording import load_recording
    run_dir = Path(args.run_dir)
    if not (run_dir / "signals.npz").exists():
        raise GaitflowError(f"{run_dir}: not a run folder (no signals.npz)",
                            hint="give the --out folder of a `gaitflow run`")
    load_recording(run_dir)   # refuse an incomplete folder before any work
    if args.interactive:
        from gaitflow.viz.interactive import Player, has_display
        from gaitflow.viz.recording import load_recording
        from gaitflow.viz.video import parse_size
        if not has_display():
            raise GaitflowError("no display for an interactive window (DISPLAY is not set)",
                                hint="write a video instead: gaitflow render RUN_DIR --video")
        Player(load_recording(run_dir), size=parse_size(args.size), fps=args.fps, overlays=_overlays(args.overlays),
               view=args.view or "follow").show()
        return 0
    everything = not (args.video or args.gif or args.filmstrip or args.plots)
    out = check_out(args.out) if args.out else run_dir
    with RunFolder(out, keep=True) as tmp:   # the pictures join the folder together, at the end
        written = pictures(args, tmp if out == run_dir else run_dir, tmp, video=args.video or everything,
                           gif=args.gif, filmstrip=args.filmstrip or everything,
                           plots="all" if everything else args.plots, committed=out != run_dir,
                           everything=everything)
    written = [out / p.relative_to(tmp) for p in written]
    print("wrote " + (", ".join(str(p) for p in written) if written else "nothing (no signals for these pictures)"))
    return 0


def graph(args) -> int:
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.viz.graph import write_graph
    formats = _split(args.format)
    bad = [f for f in formats if f not in ("svg", "png", "pdf")]
    if bad or not formats:
        raise GaitflowError(f"--format: unknown format {bad[0] if bad else args.format!r}", hint="svg, png or pdf")
    from gaitflow.solvers.output import RunFolder, output_dir
    diagram = load_diagram(args.file, args.set)
    out = output_dir(args.out, diagram.name, run=True)
    with RunFolder(out, keep=True) as tmp:   # beside a run's files, if a run wrote the folder
        written = [out / p.relative_to(tmp) for p in write_graph(diagram, tmp, formats=tuple(formats))]
    print("wrote " + ", ".join(str(p) for p in written))
    return 0

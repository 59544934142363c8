"""``gaitflow live FILE [--host 127.0.0.1] [--port N] [--out DIR]``: the live lab in a
browser (viz/live/app.py): steer the animal with the keyboard, turn the diagram's
``live:`` knobs while it runs; the session is saved as a run folder with inputs.jsonl."""
from __future__ import annotations


def add_parser(sub) -> None:
    p = sub.add_parser("live", help="run a diagram live in a local web page: steer it, turn its knobs")
    p.add_argument("file", help="diagram YAML file (or the name of a shipped diagram, e.g. dog_live)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=0, help="port (default: a free one)")
    p.add_argument("--out", help="where the session is saved (default runs/<name>_live)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="change a parameter first")


def live(args) -> int:
    import os
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.output import output_dir
    diagram = load_diagram(args.file, args.set)
    out = output_dir(args.out, f"{diagram.name}_live", run=True)
    from gaitflow.viz.live.app import LiveLab, serve
    lab = LiveLab(diagram, out)
    serve(lab, host=args.host, port=args.port, announce=lambda text: print(text, flush=True))
    return 0

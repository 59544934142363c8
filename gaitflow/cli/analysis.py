"""``gaitflow linearize`` and ``gaitflow analyze``: a diagram's linear model and its
frequency-domain pictures (issue 13).

    gaitflow linearize FILE --input block.port [...] --output block.port [...] [--at T] [--trim]
    gaitflow analyze FILE (--input ... --output ... | --loop block.port) [--gain block.param --range a:b]
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gaitflow.blocks.framework.errors import GaitflowError, Loc

_CMD = Loc("<command line>")
PLOTS = ("bode", "nyquist", "pzmap", "rlocus", "step")


def _io_options(p) -> None:
    p.add_argument("file", help="diagram YAML file (or the name of a shipped diagram)")
    p.add_argument("--input", action="append", default=[], metavar="BLOCK.PORT",
                   help="a perturbation added to this signal (repeat for several)")
    p.add_argument("--output", action="append", default=[], metavar="BLOCK.PORT", help="a signal read (repeat)")
    p.add_argument("--at", type=float, default=0.0, metavar="T", help="linearise at the state reached at time T")
    p.add_argument("--trim", action="store_true", help="linearise at the steady state nearest that state")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="change a parameter")
    p.add_argument("--out", help="output folder (default runs/<diagram name>/analysis)")


def add_parsers(sub) -> None:
    lin = sub.add_parser("linearize", help="A, B, C, D of a diagram between named ports (JSON and npz)")
    _io_options(lin)
    an = sub.add_parser("analyze", help="Bode, Nyquist, pole-zero, root locus and step response of a diagram")
    _io_options(an)
    an.add_argument("--loop", metavar="BLOCK.PORT",
                    help="open the loop at this input port: margins, Bode and Nyquist of the loop transfer L")
    an.add_argument("--gain", metavar="BLOCK.PARAM", help="root locus over this parameter")
    an.add_argument("--range", metavar="A:B", help="the gain's range for the root locus (with --gain)")
    an.add_argument("--points", type=int, default=200, help="gain values in the root locus (default 200)")
    an.add_argument("--plots", default=",".join(PLOTS), help=f"comma list of {', '.join(PLOTS)}")


def _load(args):
    from gaitflow.diagrams.model.loader import load_diagram
    return load_diagram(args.file, args.set)


def _out_dir(args, diagram) -> Path:
    """``--out``, else runs/<diagram name>/analysis (a name a diagram cannot steer elsewhere)."""
    from gaitflow.solvers.output import check_out, output_dir
    if args.out:
        return check_out(args.out)
    return check_out(str(output_dir(None, diagram.name) / "analysis"))


def _print_matrix(name, M, rows, cols) -> None:
    print(f"{name} =")
    width = max([len(c) for c in cols] + [12])
    print(" " * 24 + "".join(f"{c:>{width + 2}}" for c in cols))
    for r, row in zip(rows, M):
        print(f"  {r:<22}" + "".join(f"{v:>{width + 2}.6g}" for v in row))


def _write_model(lin, out: Path, stem: str = "linearization") -> list[Path]:
    from gaitflow.solvers.files import atomic_write
    out.mkdir(parents=True, exist_ok=True)
    js, npz = out / f"{stem}.json", out / f"{stem}.npz"
    atomic_write(js, lambda fh: fh.write(json.dumps(lin.as_dict(), indent=2) + "\n"))
    atomic_write(npz, lambda fh: np.savez(fh, A=lin.A, B=lin.B, C=lin.C, D=lin.D,
                                          states=np.array(lin.state_names), inputs=np.array(lin.input_names),
                                          outputs=np.array(lin.output_names)), binary=True)
    return [js, npz]


def linearize(args) -> int:
    from gaitflow.solvers.linearize import linearize as lin_fn
    diagram = _load(args)
    if not args.input:
        raise GaitflowError("linearize: name at least one --input block.port", _CMD)
    lin = lin_fn(diagram, args.input, args.output, at=args.at, trim=args.trim)
    print(f"{diagram.name}: linearised at t = {lin.operating_point.t:g} s"
          + (" (trimmed)" if args.trim else "") + f", {lin.n_states} states")
    _print_matrix("A", lin.A, lin.state_names, lin.state_names)
    _print_matrix("B", lin.B, lin.state_names, lin.input_names)
    _print_matrix("C", lin.C, lin.output_names, lin.state_names)
    _print_matrix("D", lin.D, lin.output_names, lin.input_names)
    print("poles: " + ", ".join(f"{p:.6g}" for p in lin.poles()))
    written = _write_model(lin, _out_dir(args, diagram))
    print("wrote " + ", ".join(map(str, written)))
    return 0


def _range(text: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise GaitflowError(f"--range {text!r}: expected A:B, two numbers", _CMD) from None
    if not (np.isfinite(a) and np.isfinite(b)) or a == b:
        raise GaitflowError(f"--range {text!r}: expected two different finite numbers", _CMD)
    return a, b


def analyze(args) -> int:
    from gaitflow.solvers.linearize import linearize as lin_fn
    from gaitflow.solvers.linearize import loop_transfer, root_locus
    from gaitflow.solvers.lti import margins
    from gaitflow.viz import analysis as pics
    diagram = _load(args)
    wanted = [p.strip() for p in args.plots.split(",") if p.strip()]
    bad = [p for p in wanted if p not in PLOTS]
    if bad:
        raise GaitflowError(f"--plots: unknown plot {bad[0]!r}", _CMD, hint=f"plots: {', '.join(PLOTS)}")
    if args.gain and not args.range:
        raise GaitflowError("--gain needs --range A:B", _CMD)
    if not args.loop and not (args.input and args.output):
        raise GaitflowError("analyze: give --loop BLOCK.PORT, or --input and --output", _CMD)
    kw = {"at": args.at, "trim": args.trim}
    out = _out_dir(args, diagram)
    out.mkdir(parents=True, exist_ok=True)
    summary: dict = {"diagram": diagram.name}
    written: list[Path] = []
    loop = loop_transfer(diagram, args.loop, **kw) if args.loop else None
    closed = lin_fn(diagram, args.input, args.output, **kw) if args.input and args.output else None
    siso = loop if loop is not None else closed
    if loop is not None:
        m = margins(loop)
        summary["loop"] = {"at": args.loop, **m.as_dict()}
        written += _write_model(loop, out, "loop")
        print(f"loop at {args.loop}: gain margin {m.gain_margin_db:.4g} dB at {m.phase_crossover:.4g} rad/s, "
              f"phase margin {m.phase_margin:.4g} deg at {m.gain_crossover:.4g} rad/s")
    if closed is not None:
        summary["model"] = closed.as_dict()
        written += _write_model(closed, out)
        print("poles: " + ", ".join(f"{p:.6g}" for p in closed.poles()))
    if siso.n_inputs != 1 or siso.n_outputs != 1:
        raise GaitflowError("analyze draws single-input single-output models: one --input, one --output", _CMD)
    if "bode" in wanted:
        written += pics.save(pics.bode(siso), out / "bode")
    if "nyquist" in wanted:
        written += pics.save(pics.nyquist(siso), out / "nyquist")
    if "pzmap" in wanted:
        written += pics.save(pics.pole_zero(closed if closed is not None else siso), out / "pzmap")
    if "step" in wanted and closed is not None:
        fig, figs = pics.step(closed)
        summary["step_response"] = figs
        written += pics.save(fig, out / "step")
    if args.gain and "rlocus" in wanted:
        a, b = _range(args.range)
        ins, outs = (args.input, args.output) if closed is not None else ([args.loop], [args.loop])
        if closed is None:
            raise GaitflowError("--gain: the root locus is of the closed loop; give --input and --output too", _CMD)
        gains, poles = root_locus(diagram, ins, outs, args.gain, np.linspace(a, b, max(args.points, 2)), **kw)
        written += pics.save(pics.root_locus(gains, poles, args.gain, f"Root locus over {args.gain}"), out / "rlocus")
        summary["root_locus"] = {"gain": args.gain, "range": [a, b],
                                 "first_unstable": next((float(g) for g, p in zip(gains, poles)
                                                         if np.any(p.real > 0)), None)}
    from gaitflow.blocks.framework.values import jsonable
    from gaitflow.solvers.files import atomic_write
    path = out / "analysis.json"
    atomic_write(path, lambda fh: fh.write(json.dumps(jsonable(summary), indent=2) + "\n"))
    written.append(path)
    print("wrote " + ", ".join(map(str, written)))
    return 0

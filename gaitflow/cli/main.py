"""The ``gaitflow`` command line: run, validate, blocks, schema, sweep, sweep-plot, render, graph.

User errors print ``file:line:col: error: ...`` and exit non-zero, never a traceback:
2 for a bad diagram or command line, 1 for a run that stopped or failed.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gaitflow.blocks.framework.errors import GaitflowError

EXIT_RUN_FAILED = 1
EXIT_USAGE = 2


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="gaitflow", description="Block diagrams for legged locomotion.")
    sub = p.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="simulate a diagram and write signals, summary and plots")
    run.add_argument("file", help="diagram YAML file (or the name of a shipped diagram)")
    run.add_argument("--duration", type=float, help="simulated time [s]")
    run.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                     help="change a parameter: block.param=value or diagram_param=value")
    run.add_argument("--out", help="output folder (default runs/<diagram name>)")
    run.add_argument("--solver", help="integrator (rk4, euler, semi_implicit_euler, RK45, ...)")
    run.add_argument("--seed", type=int, help="random seed")
    run.add_argument("--no-plots", action="store_true", help="do not write plots")
    run.add_argument("--quiet", action="store_true", help="print only errors")
    from gaitflow.cli.render import add_run_options as _add_viz_run_options
    _add_viz_run_options(run)   # --video, --gif, --plots and their options

    val = sub.add_parser("validate", help="check a diagram: exit 0, or 2 with the errors")
    val.add_argument("file")
    val.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")

    blocks = sub.add_parser("blocks", help="list every block type with its ports and parameters")
    blocks.add_argument("--json", action="store_true", help="machine-readable output")

    schema = sub.add_parser("schema", help="write the JSON Schema of the diagram format")
    schema.add_argument("--out", help="file to write (default: standard output)")

    from gaitflow.cli.sweep import add_parsers as _add_sweep_parsers
    _add_sweep_parsers(sub)   # sweep, sweep-plot
    from gaitflow.cli.render import add_parsers as _add_viz_parsers
    _add_viz_parsers(sub)     # render, graph
    return p


def main(argv: list[str] | None = None) -> int:
    restore = None
    try:   # from the first import on: a Ctrl-C at any moment ends without a traceback
        from gaitflow.solvers.output import sigterm_as_interrupt
        restore = sigterm_as_interrupt()   # a kill ends like Ctrl-C: no temporary file is left behind
        args = _parser().parse_args(argv)   # (inside: building the parser imports the viz options)
        return {"run": _run, "validate": _validate, "blocks": _blocks, "schema": _schema,
                "sweep": _sweep, "sweep-plot": _sweep_plot, "render": _render, "graph": _graph}[args.command](args)
    except GaitflowError as exc:
        print(exc.format(), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:   # output piped into e.g. head
        sys.stderr.close()
        return 0
    finally:
        if restore is not None:
            restore()


def _run(args) -> int:
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.metrics import check_metrics
    from gaitflow.solvers.output import RunFolder, output_dir
    from gaitflow.solvers.simulate import simulate
    diagram = load_diagram(args.file, args.set, args.duration)
    check_metrics(diagram)
    out = output_dir(args.out, diagram.name, run=True)
    result = simulate(diagram, solver=args.solver, seed=args.seed, progress=None if not args.quiet else False)
    with RunFolder(out) as tmp:   # the folder appears whole, with its plots and video, or not at all
        written = result.write_files(tmp)[:2]
        if not args.no_plots:
            from gaitflow.viz.plots import plot_signals
            written += plot_signals(tmp)
        from gaitflow.cli.render import after_run as _viz_after_run
        written += _viz_after_run(args, tmp)   # --video, --gif, --plots
    written = [out / p.relative_to(tmp) for p in written]
    if not args.quiet:
        s = result.summary()
        rtf = s["real_time_factor"]
        print(f"{diagram.name}: {s['status']}, {s['simulated_s']:.3g} s simulated in {s['wall_time_s']:.3g} s"
              + (f" ({rtf:.1f}x real time)" if rtf else ""))
        for key, value in s["metrics"].items():
            print(f"  {key}: {json.dumps(value)}")
        print("wrote " + ", ".join(str(p) for p in written))
    if result.status != "ok":
        print(f"error: {result.message}", file=sys.stderr)
        return EXIT_RUN_FAILED
    return 0


def _validate(args) -> int:
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.metrics import check_metrics
    from gaitflow.solvers.simulate import check_solver
    diagram = load_diagram(args.file, args.set)
    check_metrics(diagram)
    system = CompiledSystem(diagram)   # rates fit the step, states are well formed
    check_solver(diagram, None, system)
    print(f"{args.file}: ok ({len(diagram.blocks)} blocks, {len(diagram.connections)} connections)")
    return 0


def _blocks(args) -> int:
    from gaitflow.blocks.framework.registry import all_blocks
    from gaitflow.blocks.framework.values import jsonable
    table = {}
    for name, cls in all_blocks().items():
        static = cls.inputs, cls.outputs
        table[name] = {
            "summary": cls.summary(),
            "inputs": [{"name": p.name, "shape": p.shape, "dtype": p.dtype, "unit": p.unit, "doc": p.doc} for p in static[0]],
            "outputs": [{"name": p.name, "shape": p.shape, "dtype": p.dtype, "unit": p.unit, "doc": p.doc} for p in static[1]],
            "params": [{"name": p.name, "kind": p.kind, "default": None if p.required else jsonable(p.default),
                        "unit": p.unit, "bounds": p.bounds, "doc": p.doc} for p in cls.params],
        }
    if args.json:
        print(json.dumps(table, indent=2))
        return 0
    for name, info in table.items():
        print(f"{name}: {info['summary']}")
        for side in ("inputs", "outputs"):
            if info[side]:
                ports = ", ".join(f"{p['name']}{_shape(p['shape'])} [{p['unit']}]" for p in info[side])
                print(f"    {side}: {ports}")
        for p in info["params"]:
            default = "required" if p["default"] is None else f"= {p['default']}"
            print(f"    {p['name']} ({p['kind']}) {default} [{p['unit']}]  {p['doc']}")
    return 0


def _shape(shape) -> str:
    if shape is None:
        return "(inherited)"
    return "" if shape == () else str(tuple(shape))


def _schema(args) -> int:
    from gaitflow.diagrams.model.schema import diagram_schema
    text = json.dumps(diagram_schema(), indent=2)
    if args.out:
        from gaitflow.solvers.simulate import atomic_write
        atomic_write(Path(args.out), lambda fh: fh.write(text + "\n"))
    else:
        print(text)
    return 0


def _sweep(args) -> int:
    from gaitflow.cli.sweep import sweep
    return sweep(args)


def _sweep_plot(args) -> int:
    from gaitflow.cli.sweep import sweep_plot
    return sweep_plot(args)


def _render(args) -> int:
    from gaitflow.cli.render import render
    return render(args)


def _graph(args) -> int:
    from gaitflow.cli.render import graph
    return graph(args)

"""The ``gaitflow`` command line: run, validate, blocks, schema, sweep, sweep-plot, render, graph,\nnew-creature, import-creature.

User errors print ``file:line:col: error: ...`` and exit non-zero, never a traceback:
2 for a bad diagram or command line, 1 for a run that stopped or failed.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gaitflow.blocks.framework.errors import GaitflowError
from gaitflow.cli.exits import EXIT_INTERRUPTED, EXIT_RUN_FAILED, EXIT_USAGE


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
    run.add_argument("--replay", metavar="INPUTS", help="apply a live session's inputs.jsonl at its recorded steps "
                     "(to its end, or --duration): the session's trajectory again")
    from gaitflow.cli.render import add_run_options as _add_viz_run_options
    _add_viz_run_options(run)   # --video, --gif, --plots and their options

    run.add_argument("--creature", metavar="FILE", help="walk this creature file instead of the diagram's")

    val = sub.add_parser("validate", help="check a diagram or a creature file: exit 0, or 2 with the errors")
    val.add_argument("file", help="diagram or creature YAML file (or a shipped one's name)")
    val.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    val.add_argument("--creature", metavar="FILE", help="the diagram with this creature file instead of its own")

    from gaitflow.cli.blocks import add_parser as _add_blocks_parser
    _add_blocks_parser(sub)   # blocks [--json | --markdown]

    schema = sub.add_parser("schema", help="write the JSON Schema of the diagram (or creature) format")
    schema.add_argument("--out", help="file to write (default: standard output)")
    schema.add_argument("--creature", action="store_true", help="the creature file's schema")
    from gaitflow.cli.creature import add_parser as _add_creature_parser
    _add_creature_parser(sub)  # new-creature
    from gaitflow.cli.import_creature import add_parser as _add_import_parser
    _add_import_parser(sub)    # import-creature

    from gaitflow.cli.sweep import add_parsers as _add_sweep_parsers
    _add_sweep_parsers(sub)   # sweep, sweep-plot
    from gaitflow.cli.render import add_parsers as _add_viz_parsers
    _add_viz_parsers(sub)     # render, graph
    from gaitflow.cli.analysis import add_parsers as _add_analysis_parsers
    _add_analysis_parsers(sub)   # linearize, analyze
    from gaitflow.cli.compile import add_parser as _add_compile_parser
    _add_compile_parser(sub)  # compile
    from gaitflow.cli.live import add_parser as _add_live_parser
    _add_live_parser(sub)     # live
    return p


def main(argv: list[str] | None = None) -> int:
    restore = None
    try:   # from the first import on: a Ctrl-C at any moment ends without a traceback
        from gaitflow.solvers.output import note_interrupts, sigterm_as_interrupt
        note_interrupts()
        restore = sigterm_as_interrupt()   # a kill ends like Ctrl-C: no temporary file is left behind
        args = _parser().parse_args(argv)   # (inside: building the parser imports the viz options)
        return {"run": _run, "validate": _validate, "blocks": _blocks, "schema": _schema,
                "sweep": _sweep, "sweep-plot": _sweep_plot, "render": _render, "graph": _graph,
                "linearize": _linearize, "analyze": _analyze,
                "compile": _compile, "live": _live, "new-creature": _new_creature,
                "import-creature": _import_creature}[args.command](args)
    except GaitflowError as exc:
        print(exc.format(), file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:   # output piped into e.g. head
        sys.stderr.close()
        return 0
    except Exception:
        # a Ctrl-C inside an import's C code (numpy's) surfaces as another exception, an
        # ImportError or a RuntimeError from class creation: it is still an interruption
        from gaitflow.solvers.output import was_interrupted
        if not was_interrupted():
            raise
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if restore is not None:
            restore()


def _run(args) -> int:
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.metrics import check_metrics
    from gaitflow.solvers.output import RunFolder, output_dir
    from gaitflow.solvers.simulate import simulate
    diagram = load_diagram(args.file, _with_creature(args), args.duration)
    check_metrics(diagram)
    out = output_dir(args.out, diagram.name, run=True)
    if args.replay:   # a stepping session, its inputs applied at their steps (solvers/session.py)
        from gaitflow.solvers.session import INPUTS, read_inputs, replay
        entries = read_inputs(args.replay)
        result = replay(diagram, entries, until=args.duration, seed=args.seed, solver=args.solver).result()
    else:
        result = simulate(diagram, solver=args.solver, seed=args.seed, progress=None if not args.quiet else False)
    with RunFolder(out) as tmp:   # the folder appears whole, with its plots and video, or not at all
        written = result.write_files(tmp)[:2]
        if args.replay:
            written.append(tmp / INPUTS)
            written[-1].write_bytes(Path(args.replay).read_bytes())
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
    # what run does before its first step: settings and metric entries (when loaded),
    # metric names, code generation (rates fit the step, states are well formed), the
    # solver for this diagram, and a context (initial states, block caches, seeded streams)
    from gaitflow.cli.creature import creature_path, validate_creature
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    from gaitflow.solvers.metrics import check_metrics
    from gaitflow.solvers.simulate import check_solver
    creature = creature_path(args.file)
    if creature is not None:
        return validate_creature(creature)
    diagram = load_diagram(args.file, _with_creature(args))
    check_metrics(diagram)
    system = CompiledSystem(diagram)
    check_solver(diagram, None, system)
    system.new_context()
    print(f"{args.file}: ok ({len(diagram.blocks)} blocks, {len(diagram.connections)} connections)")
    return 0


def _with_creature(args) -> list[str]:
    """The --set assignments, with --creature FILE as creature=FILE."""
    return list(args.set) + ([f"creature={args.creature}"] if getattr(args, "creature", None) else [])


def _new_creature(args) -> int:
    from gaitflow.cli.creature import new_creature
    return new_creature(args)


def _import_creature(args) -> int:
    from gaitflow.cli.import_creature import import_creature_command
    return import_creature_command(args)


def _blocks(args) -> int:
    from gaitflow.cli.blocks import blocks
    return blocks(args)


def _schema(args) -> int:
    if args.creature:
        from gaitflow.blocks.locomotion.creature import creature_schema
        text = json.dumps(creature_schema(), indent=2)
    else:
        from gaitflow.diagrams.model.schema import diagram_schema
        text = json.dumps(diagram_schema(), indent=2)
    if args.out:
        from gaitflow.solvers.files import atomic_write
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


def _compile(args) -> int:
    from gaitflow.cli.compile import compile_command
    return compile_command(args)


def _live(args) -> int:
    from gaitflow.cli.live import live
    return live(args)


def _graph(args) -> int:
    from gaitflow.cli.render import graph
    return graph(args)


def _linearize(args) -> int:
    from gaitflow.cli.analysis import linearize
    return linearize(args)


def _analyze(args) -> int:
    from gaitflow.cli.analysis import analyze
    return analyze(args)

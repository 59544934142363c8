"""``gaitflow sweep`` and ``gaitflow sweep-plot`` (wired into :mod:`gaitflow.cli`; the sweep
itself is :mod:`gaitflow.sweeps`, its pictures :mod:`gaitflow.viz.sweep_plots`).

    gaitflow sweep EXPERIMENT.yaml --out DIR [--workers N] [--scheduler ADDRESS] [--resume]
                   [--timeout S] [--backend auto|dask|processes|inline] [--format auto|parquet|csv]
                   [--dry-run] [--no-plots] [--quiet]
    gaitflow sweep-plot DIR [--heatmap METRIC --x AXIS --y AXIS | --line METRIC --x AXIS [--by AXIS]
                            | --variants METRIC[,METRIC...] [--by AXIS]] [--variant NAME] [--out FILE]

Exit status of ``sweep``: 0 when every run has a row and none failed (a dog that fell
is an outcome, not a failure), 1 when some runs failed (their rows say why), 2 for a
bad experiment file or command line, 130 when interrupted (the table holds what was
done; ``--resume`` goes on).
"""
from __future__ import annotations

import sys
from pathlib import Path

from gaitflow.cli.exits import EXIT_RUN_FAILED


def add_parsers(sub) -> None:
    sw = sub.add_parser("sweep", help="run an experiment: a parameter sweep or a comparison of variants")
    sw.add_argument("file", help="experiment YAML file (or a shipped experiment's name: slip_map)")
    sw.add_argument("--out", help="output folder (default runs/sweeps/<experiment name>)")
    sw.add_argument("--workers", type=int, help="worker processes on this machine (default: one per core)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler (tcp://host:8786)")
    sw.add_argument("--resume", action="store_true", help="go on with the sweep in --out: skip the runs recorded")
    sw.add_argument("--rerun-failed", action="store_true", help="with --resume: run the failed runs again")
    sw.add_argument("--timeout", type=float, metavar="S", help="seconds per run (default: the file's timeout_s)")
    sw.add_argument("--backend", default="auto", choices=("auto", "dask", "processes", "inline"),
                    help="auto: Dask's local cluster where Dask is installed, else the standard library")
    sw.add_argument("--format", default="auto", choices=("auto", "parquet", "csv"), help="table format")
    sw.add_argument("--dry-run", action="store_true", help="check the file and list the runs; run nothing")
    sw.add_argument("--no-plots", action="store_true", help="do not draw the experiment's plots")
    sw.add_argument("--quiet", action="store_true", help="print only errors")

    pl = sub.add_parser("sweep-plot", help="plot a sweep's table (the experiment's plots, or one given here)")
    pl.add_argument("dir", help="the sweep's output folder (or its results table)")
    kind = pl.add_mutually_exclusive_group()
    kind.add_argument("--heatmap", metavar="METRIC", help="a metric over two axes (--x, --y)")
    kind.add_argument("--line", metavar="METRIC", help="a metric over one axis (--x), lines --by")
    kind.add_argument("--variants", metavar="METRICS", help="comma-separated metrics, variants side by side")
    pl.add_argument("--x")
    pl.add_argument("--y")
    pl.add_argument("--by", help="an axis (or 'variant') to group by")
    pl.add_argument("--variant", help="heat map of this variant only")
    pl.add_argument("--title")
    pl.add_argument("--out", help="file to write (default DIR/plots/<name>.png)")


def sweep(args) -> int:
    from gaitflow.blocks.framework.errors import GaitflowError, Loc
    from gaitflow.sweeps.experiment import load_experiment
    from gaitflow.sweeps.run import run_sweep
    if args.workers is not None and args.scheduler:
        raise GaitflowError("--workers is for this machine; with --scheduler the cluster's workers run",
                            Loc("<command line>"), hint="give one of them")
    if args.rerun_failed and not args.resume:
        raise GaitflowError("--rerun-failed goes with --resume", Loc("<command line>"))
    exp = load_experiment(args.file)
    runs = exp.runs()
    if args.dry_run:
        print(f"{exp.source}: ok ({len(runs)} runs: {len(exp.variants)} variant(s) x "
              f"{len(runs) // max(1, len(exp.variants) * len(exp.seeds))} point(s) x {len(exp.seeds)} seed(s))")
        for axis in exp.axes:
            shown = ", ".join(map(str, axis.values[:8])) + (", ..." if len(axis.values) > 8 else "")
            how = "cases" if axis.is_cases else ("applied as a change" if axis.applied else "used as ${" + axis.name + "}")
            print(f"  axis {axis.name} ({len(axis.values)}, {how}): {shown}")
        for run in runs[:5]:
            print(f"  {run.label()}")
        if len(runs) > 5:
            print(f"  ... {len(runs) - 5} more")
        return 0
    from gaitflow.solvers.output import output_dir
    out = output_dir(args.out, exp.name, "sweeps")
    report = run_sweep(exp, out, workers=args.workers, scheduler=args.scheduler, backend=args.backend,
                       resume=args.resume, rerun_failed=args.rerun_failed, timeout=args.timeout, fmt=args.format,
                       progress=False if args.quiet else None)
    if not args.no_plots and exp.plots and report.rows and not report.interrupted:
        from gaitflow.viz.sweep_plots import plot_experiment
        plot_experiment(out)
    for w in report.warnings:
        print(w, file=sys.stderr)
    counts = report.counts
    failed = counts.get("failed", 0)
    if not args.quiet:
        shown = ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
        where = f"{report.backend}, {report.workers} worker{'s' if report.workers != 1 else ''}"
        print(f"{exp.name}: {len(report.rows)}/{len(runs)} runs ({shown}) in {report.wall_time_s:.1f} s ({where}); "
              f"{report.executed} run now, {report.skipped} found done")
        print(f"wrote {report.table_path}")
        for row in [r for r in report.rows if r["status"] == "failed"][:5]:
            print(f"  point {row['point_id']}: {row['failure']}: {row['message']}", file=sys.stderr)
    if report.interrupted:
        print(f"interrupted: {len(report.rows)} of {len(runs)} runs are in {report.table_path}; "
              f"--resume goes on", file=sys.stderr)
        return 130
    return EXIT_RUN_FAILED if failed else 0


def sweep_plot(args) -> int:
    from gaitflow.blocks.framework.errors import GaitflowError, Loc
    from gaitflow.sweeps.table import read_table
    from gaitflow.viz.sweep_plots import plot, plot_experiment
    folder = Path(args.dir) if Path(args.dir).is_dir() else Path(args.dir).parent
    cmd = Loc("<command line>")
    if not (args.heatmap or args.line or args.variants):
        if args.out:
            raise GaitflowError("--out names one plot: give --heatmap, --line or --variants", cmd)
        paths = plot_experiment(folder)
        if not paths:
            raise GaitflowError(f"{folder}: the experiment asks for no plots", cmd,
                                hint="give --heatmap METRIC --x A --y B, --line METRIC --x A, or --variants M1,M2")
    else:
        table = read_table(args.dir)
        if args.heatmap:
            spec = {"kind": "heatmap", "metrics": [args.heatmap], "x": args.x, "y": args.y}
            need = ("x", "y")
        elif args.line:
            spec = {"kind": "line", "metrics": [args.line], "x": args.x, "by": args.by}
            need = ("x",)
        else:
            spec = {"kind": "variants", "metrics": [m.strip() for m in args.variants.split(",") if m.strip()],
                    "by": args.by}
            need = ()
        for key in need:
            if not spec.get(key):
                raise GaitflowError(f"a {spec['kind']} needs --{key} AXIS", cmd,
                                    hint=f"axes: {', '.join(table.axes + ['variant'])}")
        for key in ("x", "y", "by"):
            if spec.get(key) and spec[key] not in table.axes + ["variant", "seed"]:
                raise GaitflowError(f"--{key}: {spec[key]!r} is not an axis of the sweep", cmd,
                                    hint=f"axes: {', '.join(table.axes + ['variant'])}")
        for m in spec["metrics"]:
            if m not in table.metrics:
                raise GaitflowError(f"{m!r} is not a metric of the sweep", cmd, hint=f"metrics: {', '.join(table.metrics)}")
        if args.variant:
            spec["variant"] = args.variant
        if args.title:
            spec["title"] = args.title
        name = "_".join(str(p).replace(".", "-") for p in
                        [spec["kind"], *spec["metrics"][:2], *(spec[k] for k in ("x", "y", "by") if spec.get(k))])
        paths = [plot(table, spec, Path(args.out) if args.out else folder / "plots" / f"{name}.png")]
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0

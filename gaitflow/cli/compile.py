"""``gaitflow compile FILE``: print the step code a diagram compiles to (solvers.compile).

    gaitflow compile FILE [--set NAME=VALUE] [--step S] [--checked]

Signals are named after their block and port (``kd__y``); a block that is not inlined
is called as ``_O<i>`` (output), ``_D<i>`` (derivative) or ``_U<i>`` (update) with its
inputs in its ``Inputs`` namedtuple ``_In<i>`` (``_Nothing<i>`` when it reads none of
them at that point: inputs without direct feedthrough); constants a template could not write as
numbers are ``_c<k>``. A legend of those names heads the listing.
"""
from __future__ import annotations


def add_parser(sub) -> None:
    cp = sub.add_parser("compile", help="print the Python code a diagram's step compiles to")
    cp.add_argument("file", help="diagram YAML file (or the name of a shipped diagram)")
    cp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="change a parameter: block.param=value or diagram_param=value")
    cp.add_argument("--step", type=float, help="step [s] to compile for (default: the diagram's)")
    cp.add_argument("--checked", action="store_true",
                    help="also print major_checked, the variant that stops at the first NaN or infinity")


def compile_command(args) -> int:
    from gaitflow.diagrams.model.loader import load_diagram
    from gaitflow.solvers.compile import CompiledSystem
    diagram = load_diagram(args.file, args.set)
    system = CompiledSystem(diagram, args.step)
    print(listing(system, checked=args.checked), end="")
    return 0


def listing(system, checked: bool = False) -> str:
    """The legend and the generated functions of a compiled system, as text."""
    lines = [f"# {system.diagram.name} ({system.diagram.source}), step {system.step:g} s",
             "# rate groups (oh/uh index: period in steps, blocks):" + ("" if system.groups else " none")]
    for g, group in enumerate(system.groups):
        period = "constant" if group.period_steps == 0 else f"every {group.period_steps} steps"
        offset = f" from step {group.offset_steps}" if group.offset_steps else ""
        lines.append(f"#   {g}: {period}{offset}: {', '.join(group.blocks)}")
    called = []
    for i, blk in enumerate(system.blocks):
        calls = [f"_{k}{i}(" for k in ("O", "D", "U") if f"_{k}{i}(" in system.source]
        if calls:
            called.append(f"#   {i}: {blk.name} ({blk.type_name}): {', '.join(c[:-1] for c in calls)}")
    lines.append("# called blocks (S[i] is block i's state):" + ("" if called else " none, every block is inlined"))
    lines += called
    consts = sorted((k for k in system.namespace if k.startswith("_c") and k[2:].isdigit()), key=lambda k: int(k[2:]))
    for k in consts:
        lines.append(f"#   {k} = {_short(system.namespace[k])}")
    text = "\n".join(lines) + "\n\n"
    names = ["major", "major_checked", "deriv"] if checked else ["major", "deriv"]
    return text + "\n\n".join(system.sources[n] for n in names)


def _short(value) -> str:
    text = repr(value).replace("\n", " ")
    return text if len(text) <= 100 else text[:97] + "..."

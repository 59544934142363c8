"""``gaitflow validate`` of a creature file and ``gaitflow new-creature`` (docs/creature-format.md).

A creature file is recognised by its content (``legs:`` and ``gaits:``, no ``blocks:``) or
by the bare name of a shipped creature (``dog``). Validating it parses it, runs the
creature checker (blocks/locomotion/feasibility.py) and prints what carries each gait.
"""
from __future__ import annotations

import sys
from pathlib import Path

from gaitflow.blocks.framework.errors import DiagramError, GaitflowError, Loc


def creature_path(name: str) -> Path | None:
    """The creature file ``name`` means, or None when it is not a creature file: a path
    whose YAML mapping has legs and gaits and no blocks, or a shipped creature's bare name."""
    from gaitflow.diagrams import shipped
    from gaitflow.diagrams.model.yamlio import load_file
    path = Path(name)
    try:
        is_file = path.is_file()
    except OSError:   # a name too long, ...: not a creature; the diagram loader says why
        return None
    if not is_file:
        if shipped.find(name, "diagram") is None:
            return shipped.find(name, "creature")
        return None
    try:
        data = load_file(path)
    except GaitflowError:
        return None
    if isinstance(data, dict) and "legs" in data and "gaits" in data and "blocks" not in data:
        return path
    return None


def validate_creature(path: Path) -> int:
    """Parse and check a creature file: errors and warnings printed as file:line:col,
    exit 2 on an error; on success one line per gait saying what carries it."""
    from gaitflow.blocks.locomotion.creature import parse_creature
    from gaitflow.blocks.locomotion.feasibility import check_creature, format_finding, support
    from gaitflow.diagrams.model.yamlio import load_file
    data = load_file(path)
    creature = parse_creature(data, Loc(str(path), 1, 1))
    findings = check_creature(creature)
    for f in findings:
        print(format_finding(f, data, str(path)), file=sys.stderr)
    errors = [f for f in findings if f.severity == "error"]
    if errors:
        return 2
    warnings = len(findings)
    print(f"{path}: ok, a creature ({creature.n_legs} legs, {creature.mass:g} kg, legs "
          f"{creature.leg_length:.3g} m, {len(creature.gaits)} gaits)"
          + (f", {warnings} warning{'s' if warnings > 1 else ''}" if warnings else ""))
    for g in creature.gaits:
        print(f"  {support(creature, g).describe()}")
    return 0


def scaled_creature(legs: int, mass: float, leg_length: float, like: str | None = None,
                    name: str | None = None) -> dict:
    """blocks/locomotion/scaling.make_creature from its shipped template."""
    from gaitflow.blocks.locomotion.scaling import make_creature, template_name
    from gaitflow.diagrams import shipped
    from gaitflow.diagrams.model.yamlio import load_file
    template = load_file(shipped.find(template_name(like, legs), "creature"))
    return make_creature(template, legs, mass, leg_length, like, name)


def add_parser(sub) -> None:
    p = sub.add_parser("new-creature", help="write a creature file that passes the creature checker")
    p.add_argument("--legs", type=int, required=True, help="number of legs (2 to 8)")
    p.add_argument("--mass", type=float, required=True, help="body mass [kg]")
    p.add_argument("--leg-length", type=float, required=True, help="hip to foot, leg straight [m]")
    p.add_argument("--like", default=None, help="the body plan: dog, cat, horse, hexapod, spider, biped "
                   "(default: by the number of legs)")
    p.add_argument("--name", help="the creature's name (default: from --like and --legs)")
    p.add_argument("--out", help="file to write (default: standard output)")


def new_creature(args) -> int:
    import yaml

    from gaitflow.blocks.locomotion.creature import parse_creature
    from gaitflow.blocks.locomotion.feasibility import creature_errors
    data = scaled_creature(args.legs, args.mass, args.leg_length, args.like, args.name)
    errors = creature_errors(parse_creature(data))
    if errors:   # a body plan these numbers do not fit: say so, write nothing
        raise DiagramError([GaitflowError(e.message, Loc("<command line>"), e.hint) for e in errors])
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)
    if args.out:
        from gaitflow.solvers.files import atomic_write
        atomic_write(Path(args.out), lambda fh: fh.write(text))
        print(f"wrote {args.out}")
    else:
        print(text, end="")
    return 0

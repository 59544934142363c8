"""``gaitflow import-creature FILE``: a creature file from a URDF or MJCF model
(blocks/locomotion/robot_models.py reads it, creature_import.py measures it;
docs/creature-format.md "Import a creature")."""
from __future__ import annotations

import sys
from pathlib import Path

from gaitflow.blocks.framework.errors import DiagramError, GaitflowError, Loc


def add_parser(sub) -> None:
    p = sub.add_parser("import-creature", help="write a creature file from a URDF or MJCF model")
    p.add_argument("file", help="the model: a URDF (<robot>) or MJCF (<mujoco>) file")
    p.add_argument("-o", "--out", help="file to write (default: standard output)")
    p.add_argument("--standing-height", type=float, metavar="H",
                   help="the c.o.g.'s standing height [m] (default: the model's default pose)")
    p.add_argument("--segments", type=int, metavar="N",
                   help="at most N segments per leg: the joints at the shortest segments become rigid")
    p.add_argument("--feet", choices=("pose", "under-hips"), default="pose",
                   help="neutral feet where the default pose has them (default), or under the hips fore and aft")
    p.add_argument("--name", help="the creature's name (default: the model's)")


def _header(report: dict, args) -> str:
    legs = "\n".join(f"#   {name}: {' -> '.join(bodies)}" for name, bodies in report["legs"].items())
    height = (f"--standing-height {args.standing_height:g}" if args.standing_height is not None
              else f"the default pose ({report['pose_height']:.3g} m)" if report["lowered_from"] is None
              else f"lowered from the default pose's {report['lowered_from']:.3g} m: its legs stood straight")
    return (f"# Imported from the {report['kind']} model {report['model']!r} ({args.file}) by\n"
            f"#   gaitflow import-creature {args.file}\n"
            f"# {report['bodies']} bodies, trunk {report['trunk']!r}; the legs (model bodies, hip to foot):\n{legs}\n"
            "# Measured from the model: body.mass (all bodies), body.inertia (about the c.o.g., trunk axes),\n"
            "# each leg's hip, segments, bend and stance_offset (its foot at the default pose);\n"
            f"# body.height: {height}.\n"
            "# TO FILL IN: gaits (a starting point: new-creature's table Froude-scaled to these legs),\n"
            "# joint_limits (only the knee's side is set), reach (cut to what the legs reach),\n"
            "# body.size (from the hips' extent), head, tail. Check with: gaitflow validate THIS_FILE\n")


def _template(legs: int) -> dict:
    """The shipped creature new-creature scales for ``legs`` legs."""
    from gaitflow.blocks.locomotion.scaling import template_name
    from gaitflow.diagrams import shipped
    from gaitflow.diagrams.model.yamlio import load_file
    return load_file(shipped.find(template_name(None, legs), "creature"))


def import_creature_command(args) -> int:
    import yaml

    from gaitflow.blocks.locomotion.creature import parse_creature
    from gaitflow.blocks.locomotion.creature_import import import_creature
    from gaitflow.blocks.locomotion.feasibility import creature_errors
    from gaitflow.blocks.locomotion.robot_models import read_model
    cmd = Loc("<command line>")
    if args.standing_height is not None and not 0 < args.standing_height < 1e6:
        raise GaitflowError("import-creature: --standing-height must be a positive number of metres", cmd)
    if args.segments is not None and args.segments < 2:
        raise GaitflowError("import-creature: --segments must be 2 or more", cmd)
    model = read_model(args.file)
    for text in model.warnings:
        print(f"{model.loc}: warning: import: MuJoCo: {text}", file=sys.stderr)
    data, report = import_creature(model, _template, args.standing_height, args.segments, args.feet,
                                   args.name)
    errors = creature_errors(parse_creature(data))
    if errors:   # the checker's findings, at the model file: write nothing
        raise DiagramError([GaitflowError(e.message, model.loc, e.hint) for e in errors])
    text = _header(report, args) + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110)
    if args.out:
        from gaitflow.solvers.files import atomic_write
        atomic_write(Path(args.out), lambda fh: fh.write(text))
        print(f"wrote {args.out} ({len(data['legs'])} legs, {data['body']['mass']:g} kg, "
              f"legs {report['leg_length']:.3g} m)")
    else:
        print(text, end="")
    return 0

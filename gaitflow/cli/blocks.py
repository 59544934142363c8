"""``gaitflow blocks``: every registered block type, from the registry (docs/design.md §1).

    gaitflow blocks              # one summary per block, its ports and parameters, as text
    gaitflow blocks --json       # the same, machine-readable
    gaitflow blocks --markdown   # the block reference, docs/blocks.md

Everything printed comes from the declarations: the summary is the first paragraph of
the block's docstring, ports and parameters are the ``Port`` and ``Param`` objects, and
discrete state is the class's ``discrete_states`` where it declares them. Nothing is
written by hand twice, so the reference cannot drift from the code (a test compares
docs/blocks.md with ``blocks --markdown``).
"""
from __future__ import annotations

import json

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.params import ParamError, bind_params
from gaitflow.blocks.framework.values import jsonable


def add_parser(sub) -> None:
    blocks = sub.add_parser("blocks", help="list every block type with its ports and parameters")
    form = blocks.add_mutually_exclusive_group()
    form.add_argument("--json", action="store_true", help="machine-readable output")
    form.add_argument("--markdown", action="store_true", help="the block reference in Markdown (docs/blocks.md)")


def blocks(args) -> int:
    table = block_table()
    if args.json:
        print(json.dumps(table, indent=2))
    elif args.markdown:
        print(markdown(table), end="")
    else:
        print(text(table), end="")
    return 0


# ---- the table ------------------------------------------------------------------------
def block_table() -> dict[str, dict]:
    """Every registered block by type name (see :func:`block_entry`)."""
    from gaitflow.blocks.framework.registry import all_blocks
    return {name: block_entry(cls) for name, cls in all_blocks().items()}


def block_entry(cls: type[Block]) -> dict:
    """One block's summary, ports, parameters and discrete state, as plain data."""
    inputs, outputs, ports_note = _ports(cls)
    return {
        "summary": cls.summary(),
        "module": cls.__module__,
        "inputs": [_port(p) for p in inputs],
        "outputs": [_port(p) for p in outputs],
        "ports_note": ports_note,
        "params": [{"name": p.name, "kind": p.kind, "default": None if p.required else jsonable(p.default),
                    "required": p.required, "unit": p.unit, "bounds": p.bounds,
                    "choices": list(p.choices) if p.choices else None, "doc": p.doc} for p in cls.params],
        # declared like ports where a block declares it (Block.discrete_states)
        "discrete_states": [{"name": st.name, "shape": _shape_list(getattr(st, "shape", ())),
                             "dtype": getattr(st, "dtype", "float"), "unit": getattr(st, "unit", "1"),
                             "doc": getattr(st, "doc", "")}
                            for st in getattr(cls, "discrete_states", ())],
    }


def _ports(cls: type[Block]) -> tuple[tuple[Port, ...], tuple[Port, ...], str]:
    """The declared ports and a note. For a block whose ports depend on its parameters
    (math.Sum's u1, u2, ...): those of an instance with default parameters when it can
    be built, and a note that says so."""
    if cls.declare_ports is Block.declare_ports:
        return cls.inputs, cls.outputs, ""
    pset, errors = bind_params(cls.params, {})
    if not errors:
        try:
            blk = cls("reference", pset)
        except (ParamError, ValueError):
            blk = None
        if blk is not None:
            return blk.input_ports, blk.output_ports, "The ports depend on the parameters; shown here for the defaults."
    return cls.inputs, cls.outputs, "The ports depend on the parameters (see the summary)."


def _port(p: Port) -> dict:
    return {"name": p.name, "shape": _shape_list(p.shape), "dtype": p.dtype, "unit": p.unit, "doc": p.doc,
            "default": None if p.default is None else jsonable(p.default)}


def _shape_list(shape):
    return None if shape is None else list(shape)


def _shape(shape) -> str:
    if shape is None:
        return "inherited"
    if len(shape) == 0:
        return "scalar"
    return "(" + ", ".join(str(d) for d in shape) + (",)" if len(shape) == 1 else ")")


def _bounds(bounds) -> str:
    if bounds is None:
        return ""
    lo, hi = bounds
    if lo is not None and hi is not None:
        return f"[{lo:g}, {hi:g}]"
    if lo is not None:
        return f">= {lo:g}"
    return f"<= {hi:g}" if hi is not None else ""


def _value(value) -> str:
    return json.dumps(value, separators=(", ", ": "))


# ---- text -----------------------------------------------------------------------------
def text(table: dict[str, dict]) -> str:
    lines = []
    for name, info in table.items():
        lines.append(f"{name}: {info['summary']}")
        for side in ("inputs", "outputs"):
            if info[side]:
                ports = ", ".join(f"{p['name']} {_shape(p['shape'])} [{p['unit']}]" for p in info[side])
                lines.append(f"    {side}: {ports}")
        for p in info["params"]:
            default = "required" if p["required"] else f"= {_value(p['default'])}"
            lines.append(f"    {p['name']} ({p['kind']}) {default} [{p['unit']}]  {p['doc']}")
        for st in info["discrete_states"]:
            lines.append(f"    state {st['name']} {_shape(st['shape'])} [{st['unit']}]  {st['doc']}")
    return "\n".join(lines) + "\n"


# ---- markdown -------------------------------------------------------------------------
def markdown(table: dict[str, dict]) -> str:
    """The block reference: one section per block, grouped by the registry prefix."""
    out = ["# Block reference", "",
           "Generated by `gaitflow blocks --markdown` from the registry; do not edit by hand",
           "(tests/cli/test_blocks_reference.py fails when this file is out of date).",
           "Shapes: `scalar` is a single value, `inherited` takes the size of what is connected,",
           "a name such as `n_legs` is a size the block takes from its parameters (the creature's",
           "legs). Units are SI; `1` is dimensionless. Conventions: [design.md](design.md) §2;",
           "the file format: [diagram-format.md](diagram-format.md).", ""]
    groups: dict[str, list[str]] = {}
    for name in table:
        groups.setdefault(name.split(".", 1)[0], []).append(name)
    out.append("| chapter | blocks |")
    out.append("|---|---|")
    for prefix, names in groups.items():
        out.append(f"| `{prefix}` | " + ", ".join(f"[`{n.split('.', 1)[1]}`](#{_anchor(n)})" for n in names) + " |")
    out.append("")
    for prefix, names in groups.items():
        out += [f"## {prefix}", ""]
        for name in names:
            out += _markdown_block(name, table[name])
    return "\n".join(out).rstrip("\n") + "\n"


def _anchor(name: str) -> str:
    return name.lower().replace(".", "")


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _markdown_block(name: str, info: dict) -> list[str]:
    module = info["module"]
    if module.startswith("gaitflow."):   # a file of this repository; a plugin's module by name
        module = module.removeprefix("gaitflow.").replace(".", "/") + ".py"
    out = [f"### {name}", "", info["summary"], "", f"Defined in `{module}`.", ""]
    if info["ports_note"]:
        out += [info["ports_note"], ""]
    for side, title in (("inputs", "Inputs"), ("outputs", "Outputs")):
        if not info[side]:
            continue
        out += [f"{title}:", "", "| port | shape | dtype | unit | meaning |", "|---|---|---|---|---|"]
        for p in info[side]:
            doc = p["doc"] + (f" (default {_value(p['default'])}: may be left unwired)" if p["default"] is not None
                              else "")
            out.append(f"| `{p['name']}` | {_shape(p['shape'])} | {p['dtype']} | {_cell(p['unit'])} | {_cell(doc)} |")
        out.append("")
    if info["params"]:
        out += ["Parameters:", "", "| parameter | kind | default | bounds | unit | meaning |",
                "|---|---|---|---|---|---|"]
        for p in info["params"]:
            default = "required" if p["required"] else f"`{_cell(_value(p['default']))}`"
            bounds = _bounds(p["bounds"])
            if p["choices"]:
                bounds = "one of " + ", ".join(f"`{c}`" for c in p["choices"])
            out.append(f"| `{p['name']}` | {p['kind']} | {default} | {bounds} | {_cell(p['unit'])} | {_cell(p['doc'])} |")
        out.append("")
    if info["discrete_states"]:
        out += ["Discrete state:", "", "| state | shape | dtype | unit | meaning |", "|---|---|---|---|---|"]
        for st in info["discrete_states"]:
            out.append(f"| `{st['name']}` | {_shape(st['shape'])} | {st['dtype']} | {_cell(st['unit'])} | "
                       f"{_cell(st['doc'])} |")
        out.append("")
    return out

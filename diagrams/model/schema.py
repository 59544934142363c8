"""A JSON Schema of the diagram format and of every registered block's parameters,
so an editor (e.g. with the YAML language server) completes and checks a diagram."""
from __future__ import annotations

from gaitflow.blocks.framework.registry import all_blocks
from gaitflow.diagrams.model.loader import SIM_KEYS


def block_params_schema(cls) -> dict:
    props = {p.name: p.json_schema() for p in cls.params}
    required = [p.name for p in cls.params if p.required]
    out = {"type": "object", "properties": props, "additionalProperties": False}
    if required:
        out["required"] = required
    return out


def diagram_schema() -> dict:
    blocks = all_blocks()
    connection = {"type": "string", "pattern": r"^\s*[A-Za-z_][\w.]*\.\w+\s*->\s*[A-Za-z_][\w.]*\.\w+\s*$",
                  "description": "source.output -> destination.input"}
    block_variants = []
    for name, cls in blocks.items():
        block_variants.append({
            "if": {"properties": {"type": {"const": name}}, "required": ["type"]},
            "then": {"properties": {"params": block_params_schema(cls)}},
        })
    block = {
        "type": "object",
        "properties": {
            "type": {"enum": list(blocks), "description": "registered block type (gaitflow blocks)"},
            "diagram": {"type": "string", "description": "a diagram file used as a subsystem"},
            "params": {"type": "object"},
            "doc": {"type": "string"},
        },
        "additionalProperties": False,
        "allOf": block_variants,
    }
    sim_types = {"duration": "number", "step": "number", "solver": "string", "seed": "integer",
                 "log_every": "integer", "rtol": "number", "atol": "number", "diverge_limit": "number"}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "gaitflow diagram",
        "type": "object",
        "properties": {
            "name": {"type": "string"},
            "description": {"type": "string"},
            "extends": {"type": "string", "description": "base diagram file this one modifies"},
            "creature": {"type": "string", "description": "creature file, read as ${creature.<key>...}"},
            "params": {"type": "object", "description": "diagram parameters, referenced as ${name}"},
            "blocks": {"type": "object", "additionalProperties": block},
            "remove": {"type": "array", "items": {"type": "string"}},
            "connections": {"type": "array", "items": connection},
            "log": {"type": "array", "items": {"type": "string"}},
            "metrics": {"type": "array"},
            "meta": {"type": "object"},
            "live": {"type": "array", "description": "knobs gaitflow live may turn: block.param: [low, high] or [choices]",
                     "items": {"type": "object", "minProperties": 1, "maxProperties": 1,
                               "additionalProperties": {"type": "array", "minItems": 1}}},
            "simulation": {"type": "object", "additionalProperties": False,
                           "properties": {k: {"type": sim_types[k]} for k in SIM_KEYS}},
            "ports": {"type": "object", "properties": {
                "inputs": {"type": "object", "additionalProperties": {
                    "anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]}},
                "outputs": {"type": "object", "additionalProperties": {"type": "string"}}}},
        },
        "required": ["blocks"],
        "additionalProperties": False,
    }

"""Blocks built as a diagram builds them, and called directly.

``build(type, inputs, **params)`` wires a constant into every input (its value fixes the
size of the port) and returns the block from the built diagram, shapes bound. A block's
``output``/``update`` then take the inputs as a namedtuple whose fields are the block's
input port names in declared order (``inputs(block, c=..., ...)``), which a block may
read by position or by name, and a :class:`Stepper` holds its state across updates.
"""
from __future__ import annotations

import copy
from collections import namedtuple

import numpy as np
import pytest

from gaitflow.blocks.framework.block import BlockState
from gaitflow.diagrams.model.diagram import DiagramBuilder


def build(type_name: str, inputs: dict, **params):
    b = DiagramBuilder("one_block")
    b.add("blk", type_name, **params)
    for port, value in inputs.items():
        value = np.asarray(value)
        dtype = "bool" if value.dtype == bool else "float"
        b.add(f"in_{port}", "sources.Constant", k=value.astype(float).tolist(), dtype=dtype)
        b.connect(f"in_{port}.y", f"blk.{port}")
    return b.build().blocks["blk"]


def inputs(block, **values):
    """The inputs of one call, by port name (every port must be given)."""
    fields = [p.name for p in block.input_ports]
    return namedtuple(f"{type(block).__name__}Inputs", fields)(**{f: values[f] for f in fields})


class Stepper:
    """A discrete block's state across updates, as the executor keeps it: a copy of the
    initial state, its own seeded random stream and an event log."""

    def __init__(self, block, seed: int = 0):
        self.block = block
        self.events: list = []
        d = block.initial_discrete_state()
        self.state = BlockState(copy.deepcopy(d), block.make_cache(), np.random.default_rng(seed),
                                block.name, self.events)
        self.t = 0.0
        self.k = 0

    def output(self, **values):
        return self.block.output(self.t, inputs(self.block, **values), None, self.state)

    def update(self, **values):
        self.state.d = self.block.update(self.t, inputs(self.block, **values), None, self.state)
        self.k += 1
        self.t = self.k * self.block.sample_time().period
        return self.state.d


@pytest.fixture
def blocks():
    """build, inputs and Stepper, for the block tests."""
    return namedtuple("BlockTools", "build inputs Stepper")(build, inputs, Stepper)

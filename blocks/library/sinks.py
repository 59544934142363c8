"""Sinks: blocks that only record (Modelica's logging, Simulink's To Workspace)."""
from __future__ import annotations

from gaitflow.blocks.framework.block import Block, Port
from gaitflow.blocks.framework.registry import register


@register("sinks.Recorder")
class Recorder(Block):
    """Records its input u at every logged step, as ``name.u``. Declaring ``log:`` in
    the diagram does the same without a block."""

    inputs = (Port("u", None, doc="signal to record"),)
    outputs = ()
    records = True

    def output(self, t, u, x, s):
        return ()

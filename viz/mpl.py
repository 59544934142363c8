"""matplotlib without a display: the one place the Agg backend is chosen, imported when a
figure is first drawn (so ``import gaitflow.viz`` stays quick where nothing draws)."""
from __future__ import annotations


def pyplot():
    """``matplotlib.pyplot``, on the Agg backend (figures go to files, never to a window)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt

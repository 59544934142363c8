"""Diagrams: the model code in :mod:`gaitflow.diagrams.model`, and the shipped diagram
files beside it (locomotion diagrams here, ``creatures/``, ``experiments/``,
``teaching/``), found by name through :mod:`gaitflow.diagrams.shipped`."""

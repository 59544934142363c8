"""The generic block library, in the chapters of Modelica.Blocks:
sources, math, continuous, discrete, sinks."""

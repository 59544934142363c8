"""viz: pictures of what a run recorded (signals.npz, summary.json, diagram.yaml).

It reads the files a run wrote; it never reaches into the executor. pyvista and
matplotlib are imported lazily, so the framework runs where neither can draw.
"""

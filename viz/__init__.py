"""viz: pictures of what a run recorded (signals.npz, summary.json, diagram.yaml).

It reads the files a run wrote; it never reaches into the executor. pyvista and
matplotlib are imported lazily, so the framework runs where neither can draw.

* recording: ``load_recording(run_dir)`` -> Recording (signals, summary, creature, ground)
* scene, creature_model: the 3D scene (pyvista) and the animal drawn from its creature file
* video: ``write_video`` (MP4, GIF) and ``write_filmstrip`` (Figure 5)
* plots, footfall: matplotlib figures of a run (``plot_run``; ``plot_signals``)
* graph: the block diagram laid out left to right (Figure 2)
* interactive: a window with play/pause and a time slider
* cli: the ``render`` and ``graph`` subcommands, ``run --video --plots``
"""

"""The live lab (issue 15): a stepping session in a browser page (trame), steered with
the keyboard, its knobs the diagram's ``live:`` section. See viz.live.app."""

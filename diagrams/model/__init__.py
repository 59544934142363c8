"""The diagram model: the YAML reader, the loader (``extends``, subsystems, ``${...}``),
the built diagram and its JSON Schema. The shipped diagrams are the YAML files beside
this package, found through :mod:`gaitflow.diagrams.shipped`."""

"""The framework: the block model, typed parameters, the registry, errors and the
expression evaluator. It knows nothing of legs or of any block library."""

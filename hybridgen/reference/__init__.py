"""Plain-Python definitions the compiled kernels are checked against (reference search, predictors)."""

"""The compiled kernels called from Python: flows, margins, event location, trace search."""

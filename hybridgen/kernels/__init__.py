"""The compiled kernels called from Python: flows, margins, event location, trace search; and the
exploring run's cost-to-go fields."""

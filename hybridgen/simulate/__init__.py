"""Closed-loop runs: scenarios, the plant, the run loop and the run record."""

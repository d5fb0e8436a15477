"""Figures of runs: the maze with the path, controls over time, the animation."""

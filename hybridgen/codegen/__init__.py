"""Emitting C99 for a solved model: the C printer, the render spec and the templates."""

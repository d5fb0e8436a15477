"""Solving each mode symbolically with SymPy: closed-form flows, margins, rate bounds, costs."""

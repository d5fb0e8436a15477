"""A scenario hook that fails, for the test that a crashing hook still leaves a run record."""


def relax(scenario, t, mode, x):
    raise RuntimeError("this hook always fails")

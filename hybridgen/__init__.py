"""hybridgen: receding-horizon control of hybrid systems through symbolic code generation.

The pipeline, one module a stage: ``model`` (load and validate) -> ``solve`` (SymPy) -> ``emit``
(C from templates) -> ``build`` (cffi) -> ``kernels`` -> ``search``/``supervisor`` -> ``simulate``
-> ``record`` -> ``plot``. The names below are imported on first use, so the command line starts fast.
"""

import importlib

__version__ = "0.1.0"

_PUBLIC = {
    "Model": "model", "Mode": "model", "load_model": "model",
    "Trace": "kernels", "Kernels": "kernels", "Environment": "kernels", "compile_model": "kernels",
    "Supervisor": "supervisor", "Decision": "supervisor",
    "RunRecord": "record", "run_scenario": "simulate",
    "load_scenario": "scenario", "load_maze": "scenario",
    "HybridgenError": "errors", "ModelError": "errors", "ScenarioError": "errors", "BuildError": "errors",
    "RecordError": "errors",
}
__all__ = sorted(_PUBLIC) + ["__version__"]


def __getattr__(name):
    if name in _PUBLIC:
        return getattr(importlib.import_module(f".{_PUBLIC[name]}", __name__), name)
    raise AttributeError(f"module 'hybridgen' has no attribute {name!r}")

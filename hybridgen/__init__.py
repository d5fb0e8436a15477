"""hybridgen: receding-horizon control of hybrid systems through symbolic code generation.

The pipeline, one module a stage: ``model`` (load and validate) -> ``solve`` (SymPy) -> ``emit``
(C from templates) -> ``build`` (cffi) -> ``kernels`` -> ``search``/``supervisor`` -> ``simulate``
-> ``plot``.
"""

__version__ = "0.1.0"

from .errors import BuildError, HybridgenError, ModelError, ScenarioError  # noqa: E402
from .kernels import Environment, Kernels, Trace, compile_model  # noqa: E402
from .model import Mode, Model, load_model  # noqa: E402
from .scenario import load_maze, load_scenario  # noqa: E402
from .simulate import RunRecord, run_scenario  # noqa: E402
from .supervisor import Decision, Supervisor  # noqa: E402

__all__ = ["Model", "Mode", "Trace", "Supervisor", "Decision", "Kernels", "Environment", "RunRecord",
           "load_model", "compile_model", "load_scenario", "load_maze", "run_scenario",
           "HybridgenError", "ModelError", "ScenarioError", "BuildError", "__version__"]

"""hybridgen: receding-horizon control of hybrid systems through symbolic code generation."""

__version__ = "0.1.0"

"""User-facing error types: each names the file, the key path and (where known) the line."""

__all__ = ["HybridgenError", "ModelError", "ScenarioError", "BuildError", "RecordError"]


class HybridgenError(Exception):
    """A user error: printed as one line by the CLI, exit status 2.

    Parameters
    ----------
    message : str
        What was expected, in plain words.
    file : str, optional
        The file that holds the mistake.
    key : str, optional
        The key path inside that file, e.g. ``modes.forward.controls.u``.
    line : int, optional
        The 1-based line of that key, where the parser knows it.
    """

    def __init__(self, message, file=None, key=None, line=None):
        super().__init__(message)
        self.message = message
        self.file = file
        self.key = key
        self.line = line

    def __str__(self):
        where = ""
        if self.file:
            where = _printable(str(self.file)) + (f":{self.line}" if self.line else "")
        if self.key:
            key = _printable(str(self.key))
            where = f"{where}: {key}" if where else key
        text = _printable(" ".join(self.message.split()))  # always exactly one line
        return f"{where}: {text}" if where else text


def _printable(text):
    """``text`` with control characters escaped (a key or file name may hold a newline)."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


class ModelError(HybridgenError):
    """A model file is malformed or describes an ill-formed hybrid system."""


class ScenarioError(HybridgenError):
    """A scenario or maze file is malformed or inconsistent with its model."""


class BuildError(HybridgenError):
    """Generating or compiling the C kernels failed."""


class RecordError(HybridgenError):
    """A run folder is incomplete, or a file in it is not what hybridgen writes."""

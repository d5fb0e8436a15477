"""Read YAML data files safely, keeping the line of every key for error messages."""

import math
import os
import re

import yaml

__all__ = ["Source", "read_bytes", "read_source", "MAX_FILE_BYTES"]

MAX_FILE_BYTES = 4 * 1024 * 1024
MAX_NODES = 100_000
# libyaml's composer when it is there: a megabyte of text composes in milliseconds, not seconds.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
# Every YAML node but the first starts after one of these characters, so their count bounds the
# number of nodes the composer would build; counted at C speed before composing anything.
_SEPARATORS = ",:-?[]{}\n"
# YAML 1.1 reads 1e-3 and 1e999 as strings (its floats need a dot and a signed exponent); numbers
# written so are meant as numbers.
_EXPONENT_FLOAT = re.compile(r"[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+")


class Source:
    """A parsed data file: plain Python values plus the line of each key path.

    Parameters
    ----------
    path : str
        File name, used in error messages.
    data : object
        The document as dicts, lists, str, int, float, bool and None.
    lines : dict
        Maps key-path tuples (str keys, int indices) to 1-based lines.
    error : type
        The HybridgenError subclass to raise for problems in this file.
    """

    def __init__(self, path, data, lines, error):
        self.path = path
        self.data = data
        self.lines = lines
        self.error = error

    def line(self, keys):
        """Give the line of the deepest known prefix of ``keys``, or None."""
        keys = tuple(keys)
        while keys:
            if keys in self.lines:
                return self.lines[keys]
            keys = keys[:-1]
        return self.lines.get((), None)

    def fail(self, keys, message):
        """Raise this file's error type at key path ``keys``."""
        raise self.error(message, file=self.path, key=format_keys(keys), line=self.line(keys))


def format_keys(keys):
    """Render a key path as ``a.b[3].c``."""
    out = ""
    for k in keys:
        if isinstance(k, int):
            out += f"[{k}]"
        else:
            out += ("." if out else "") + str(k)
    return out or "(top level)"


def read_bytes(path, error):
    """Give the bytes of the file at ``path``, raising ``error`` when it is unreadable or larger
    than MAX_FILE_BYTES (read no further than that)."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise error(f"cannot read file: {exc.strerror or exc}", file=path) from None
    if len(raw) > MAX_FILE_BYTES:
        raise error(f"file is larger than {MAX_FILE_BYTES // (1024 * 1024)} MiB", file=path)
    return raw


def read_source(path, error):
    """Parse the YAML file at ``path`` into a :class:`Source`.

    Raises ``error`` (a HybridgenError subclass) for unreadable, non-UTF-8, oversized or
    malformed files, duplicate keys, non-finite numbers and alias bombs.
    """
    path = os.fspath(path)
    raw = read_bytes(path, error)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"file is not valid UTF-8 (byte {exc.start})", file=path) from None
    if sum(text.count(c) for c in _SEPARATORS) > MAX_NODES:
        raise error(f"file has more than {MAX_NODES} keys and items", file=path)
    try:
        node = yaml.compose(text, Loader=_LOADER)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        raise error(f"not valid YAML: {exc.problem or exc.context}", file=path, line=line) from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1 if isinstance(exc.position, int) else None
        what = f"character #x{exc.character:04x}" if isinstance(exc.character, int) else "character"
        raise error(f"not valid YAML: unacceptable {what} (control characters are not allowed)",
                    file=path, line=line) from None
    except (yaml.YAMLError, RecursionError) as exc:
        raise error(f"not valid YAML: {type(exc).__name__}", file=path) from None
    if node is None:
        raise error("file is empty; expected a mapping", file=path)
    lines = {}
    budget = [MAX_NODES]
    src = Source(path, None, lines, error)
    try:
        src.data = _construct(node, (), lines, budget, src)
    except RecursionError:
        raise error("document is nested too deeply", file=path) from None
    return src


_COLLECTION_TAGS = {yaml.SequenceNode: ("tag:yaml.org,2002:seq",),
                    yaml.MappingNode: ("tag:yaml.org,2002:map",)}
_BOOL = {"true": True, "false": False, "yes": True, "no": False, "on": True, "off": False}


def _scalar(node, keys, src):
    value = node.value
    tag = node.tag
    if node.style:  # quoted or block: a string whatever it looks like (plain style is None or "")
        return value
    if tag == "tag:yaml.org,2002:null":
        return None
    if tag == "tag:yaml.org,2002:bool":
        return _BOOL[value.lower()]
    if tag == "tag:yaml.org,2002:int":
        try:
            return int(value.replace("_", ""), 0)
        except ValueError:
            if re.fullmatch(r"[-+]?0[0-9_]+", value):
                src.fail(keys, f"ambiguous number {value!r}: YAML 1.1 reads a leading 0 as octal; "
                               "write it without leading zeros")
            return value
    if tag == "tag:yaml.org,2002:float":
        text = value.replace("_", "").lower()
        try:
            number = float(text.replace(".inf", "inf").replace(".nan", "nan"))
        except ValueError:
            src.fail(keys, f"expected a number, got {value!r}")
        if not math.isfinite(number):
            src.fail(keys, f"expected a finite number, got {value!r}")
        return number
    if tag == "tag:yaml.org,2002:str":
        if _EXPONENT_FLOAT.fullmatch(value):
            number = float(value.replace("_", ""))
            if not math.isfinite(number):
                src.fail(keys, f"expected a finite number, got {value!r}")
            return number
        return value
    src.fail(keys, f"unsupported YAML tag {tag!r}")


def _construct(node, keys, lines, budget, src):
    budget[0] -= 1
    if budget[0] < 0:
        src.fail(keys, f"document expands to more than {MAX_NODES} nodes (alias bomb?)")
    lines.setdefault(keys, node.start_mark.line + 1)
    if isinstance(node, yaml.ScalarNode):
        return _scalar(node, keys, src)
    if node.tag not in _COLLECTION_TAGS.get(type(node), (node.tag,)):  # !!set, !!omap, !!python/...
        src.fail(keys, f"unsupported YAML tag {node.tag!r}")
    if isinstance(node, yaml.SequenceNode):
        return [_construct(item, keys + (i,), lines, budget, src) for i, item in enumerate(node.value)]
    if isinstance(node, yaml.MappingNode):
        out = {}
        for knode, vnode in node.value:
            if not isinstance(knode, yaml.ScalarNode):
                src.fail(keys, "mapping keys must be plain strings")
            key = knode.value
            if key == "<<":
                src.fail(keys, "YAML merge keys ('<<') are not supported")
            if key in out:
                lines[keys + (key,)] = knode.start_mark.line + 1
                src.fail(keys + (key,), "duplicate key")
            lines[keys + (key,)] = knode.start_mark.line + 1
            out[key] = _construct(vnode, keys + (key,), lines, budget, src)
        return out
    src.fail(keys, "unsupported YAML node")

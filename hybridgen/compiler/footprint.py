"""What a model's C asks of a target's memory, measured with the target's own compiler.

The controller keeps everything in memory its caller owns: the ``<name>_workspace`` (the
search's path and the event location's open intervals), the ``<name>_controller`` and the
``<name>_command``. Their sizes depend on the target's ABI (``long`` is 4 bytes on a Cortex-M,
8 on x86-64), and the stack a controller step needs on the compiler's inlining. So both are
measured: the sizes from a probe object of ``sizeof`` arrays (read back with ``nm``), the stack
as the deepest path from ``<name>_controller_step`` through gcc's call graph
(``-fcallgraph-info=su``), each function counted with its frame from ``-fstack-usage``. Library
functions compiled elsewhere (libm, libgcc) have no frame there and count 0; they are listed.
The search has no recursion, so the deepest path is a longest path in an acyclic graph; a cycle
is reported as an error.
"""

import re
import shlex
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from hybridgen.errors import BuildError

__all__ = ["Footprint", "measure", "parse_callgraph", "deepest_path", "STRUCTS"]

STRUCTS = ("workspace", "controller", "command")  # <name>_<struct>: the caller-owned memory of a controller
_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"\\]+)\\n[^"\\]*(?:\\n(\d+) bytes \((\w+)[^"]*)?"')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


@dataclass
class Footprint:
    """The memory a controller needs on one target (bytes)."""
    target: str
    compiler: str                  # the compiler's first --version line
    flags: str
    sizes: dict                    # struct -> sizeof (B)
    stack: int                     # deepest stack of <name>_controller_step (B)
    path: list = field(default_factory=list)       # (function, frame B) along that path
    external: list = field(default_factory=list)   # functions called but compiled elsewhere


def parse_callgraph(texts):
    """Give (frames, calls) from gcc ``-fcallgraph-info=su`` files: frames maps a function's title
    to (name, bytes or None for a function compiled elsewhere, qualifier); calls maps a title to the
    set of titles it calls. A title is the function's name, prefixed by its file when static."""
    frames, calls = {}, {}
    for text in texts:
        for title, name, size, qualifier in _NODE.findall(text):
            if size or title not in frames:
                frames[title] = (name, int(size) if size else None, qualifier or "external")
        for src, dst in _EDGE.findall(text):
            calls.setdefault(src, set()).add(dst)
    return frames, calls


def deepest_path(frames, calls, entry):
    """Give (bytes, path, external): the largest sum of frames along a call path from ``entry``,
    that path as (name, frame) pairs, and the sorted names of functions compiled elsewhere
    (counted 0). Raises ValueError on recursion."""
    memo, active, external = {}, set(), set()

    def visit(v):
        if v in memo:
            return memo[v]
        if v in active:
            raise ValueError(f"recursion through {frames.get(v, (v,))[0]}: the stack has no static bound")
        active.add(v)
        name, size = frames.get(v, (v, None, ""))[:2]
        if size is None and ":" not in v:  # compiled elsewhere (a static function with no frame was inlined)
            external.add(name)
        best = (0, [])
        for w in sorted(calls.get(v, ())):
            below = visit(w)
            if below[0] > best[0]:
                best = below
        active.discard(v)
        memo[v] = ((size or 0) + best[0], [(name, size or 0)] + best[1])
        return memo[v]

    total, path = visit(entry)
    return total, path, sorted(external - {frames.get(entry, (entry,))[0]})


def _tool(cc, tool):
    """The binutils ``tool`` (nm) that goes with compiler ``cc`` (arm-none-eabi-gcc -> arm-none-eabi-nm)."""
    prog = shlex.split(cc)[0]
    stem = Path(prog).name
    prefix = stem[: -len("gcc")] if stem.endswith("gcc") else ""
    return str(Path(prog).with_name(prefix + tool)) if "/" in prog else prefix + tool


def _run(cmd, cwd):
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    except OSError as exc:
        raise BuildError(f"cannot run {cmd[0]}: {exc.strerror or exc}") from None
    if out.returncode != 0:
        raise BuildError(f"{' '.join(cmd[:1])} failed: {(out.stderr or out.stdout).strip().splitlines()[:1]}")
    return out.stdout


def measure(src_dir, name, target, cc="cc", flags="-O2"):
    """Measure the :class:`Footprint` of the model ``name`` whose emitted C is in ``src_dir``,
    compiled by ``cc`` with ``flags`` (the target's CPU flags and optimisation)."""
    src_dir = Path(src_dir).resolve()
    base = [*shlex.split(cc), "-std=c99", *shlex.split(flags), "-I", str(src_dir), "-c"]
    version = _run([*shlex.split(cc), "--version"], src_dir).splitlines()[0]
    with tempfile.TemporaryDirectory(prefix="hybridgen-footprint-") as tmp:
        tmp = Path(tmp)
        probe = tmp / "probe.c"
        probe.write_text(f'#include "{name}.h"\n' + "".join(
            f"const char hg_sizeof_{s}[sizeof({name}_{s})] = {{0}};\n" for s in STRUCTS))
        _run([*base, str(probe), "-o", str(tmp / "probe.o")], tmp)
        sizes = {}
        for line in _run([_tool(cc, "nm"), "-S", str(tmp / "probe.o")], tmp).splitlines():
            parts = line.split()
            if len(parts) == 4 and parts[3].startswith("hg_sizeof_"):
                sizes[parts[3][len("hg_sizeof_"):]] = int(parts[1], 16)
        _run([*base, "-fstack-usage", "-fcallgraph-info=su", str(src_dir / f"{name}.c"), "-o",
              str(tmp / f"{name}.o")], tmp)
        frames, calls = parse_callgraph([(tmp / f"{name}.ci").read_text()])
    entry = next((t for t, (n, _s, _q) in frames.items() if n == f"{name}_controller_step"), None)
    if entry is None:
        raise BuildError(f"{name}_controller_step is not in the call graph of {name}.c")
    stack, path, external = deepest_path(frames, calls, entry)
    return Footprint(target, version, flags, sizes, stack, path, external)

"""Where hybridgen's data files are: the C templates and the fixed runtime C; and the real types
those templates can be rendered in.

An installed package carries them in ``hybridgen/templates/`` (the wheel maps the repository's
top-level ``templates/`` there); a source checkout or an editable install reads ``templates/``
beside the package.
"""

import functools
import re
from pathlib import Path

__all__ = ["PACKAGE_DIR", "TEMPLATE_DIR", "REALS", "template_macros"]

REALS = ("double", "float")    # the C real types of the emitted code (hg_real of hg_math.h); double the default

PACKAGE_DIR = Path(__file__).resolve().parent
TEMPLATE_DIR = PACKAGE_DIR / "templates"
if not TEMPLATE_DIR.is_dir():
    TEMPLATE_DIR = PACKAGE_DIR.parent / "templates"


@functools.lru_cache(maxsize=1)
def template_macros():
    """Give the names the templates ``#define`` under fixed names (a frozenset)."""
    names = set()
    for f in sorted(TEMPLATE_DIR.iterdir()):
        if f.suffix in (".jinja", ".h", ".c"):
            names.update(re.findall(r"#\s*define\s+([A-Za-z_]\w*)", f.read_text()))
    return frozenset(names)

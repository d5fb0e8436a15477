"""Where hybridgen's data files are: the C templates and the fixed runtime C.

An installed package carries them in ``hybridgen/templates/`` (the wheel maps the repository's
top-level ``templates/`` there); a source checkout or an editable install reads ``templates/``
beside the package.
"""

import functools
import re
from pathlib import Path

__all__ = ["PACKAGE_DIR", "TEMPLATE_DIR", "template_macros"]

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

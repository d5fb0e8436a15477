"""``python -m hybridgen``: the same command line as ``hybridgen``."""

from .cli import main

raise SystemExit(main())

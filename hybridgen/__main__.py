"""``python -m hybridgen``: the same command line as ``hybridgen``."""

from hybridgen.cli import main

raise SystemExit(main())

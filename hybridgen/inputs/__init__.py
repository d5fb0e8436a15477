"""Reading input files: YAML with the line of every key, and the whitelist expression parser."""

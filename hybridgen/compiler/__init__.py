"""Building the emitted C into a Python extension with cffi, through a content-keyed cache."""

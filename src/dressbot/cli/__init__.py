"""The ``dressbot`` command line: one entry point, sub-commands that map to library calls."""

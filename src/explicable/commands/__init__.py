"""Sub-commands of the ``explicable`` command line, one a module."""

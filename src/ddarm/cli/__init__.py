"""The ``ddarm`` command."""

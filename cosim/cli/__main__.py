"""``python -m cosim.cli ...``: the same as the ``cosim`` command."""

from cosim.cli.commands import entry_point

entry_point()

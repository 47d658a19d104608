"""``python -m cosim.cli ...``: the same as the ``cosim`` command."""

from cosim.cli.main import entry_point

entry_point()

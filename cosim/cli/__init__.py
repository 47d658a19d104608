"""The ``cosim`` command line (``main``) and the supervisor that runs it in a child process
(``supervise``). A thin layer over ``cosim.api`` and ``cosim.sweep``: the top of the package.
"""

from cosim.cli.commands import entry_point, main

__all__ = ["entry_point", "main"]

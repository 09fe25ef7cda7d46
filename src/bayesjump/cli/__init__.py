"""Command-line interface: parse, call the public API, write the result.

Nothing in the library imports this package. Each subcommand lives in its own module
with ``register(subparsers)``; the handler it sets returns an exit code. Errors of the
:class:`~bayesjump.errors.BayesJumpError` family become one line on stderr and exit 2.
"""

from __future__ import annotations

from bayesjump.cli._main import main as main

__all__ = ["main"]

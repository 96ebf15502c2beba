"""The thin command line: parse arguments, call the library, print, choose the exit code.

Exit codes (docs/semantics.md, section 12): 0 success, 1 a negative answer (invalid plan,
unsolvable, a limit reached with no plan), 2 bad input, with one line naming the file, the place
and the problem, never a traceback. One module per family of commands, each registering its
commands on the group :func:`dmapf.cli.app.main`:

- :mod:`~dmapf.cli.app`: the group, one-line errors, exit codes, logging (``-v``);
- :mod:`~dmapf.cli.solve`: ``solve`` (the online framework) and ``demo``;
- :mod:`~dmapf.cli.files`: ``instance``, ``validate``, ``export``, ``render``;
- :mod:`~dmapf.cli.serve`: ``serve``;
- :mod:`~dmapf.cli.experiments`: ``import-tplp``, ``generate``, ``experiment``, ``pareto``, ``report``,
  ``bench``.
"""

from __future__ import annotations

from dmapf.cli import experiments, files, serve, solve
from dmapf.cli.app import EXTRAS, main, run

__all__ = ["EXTRAS", "experiments", "files", "main", "run", "serve", "solve"]

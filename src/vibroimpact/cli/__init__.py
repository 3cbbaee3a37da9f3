"""The ``vibroimpact`` command line (also ``python -m vibroimpact [.cli]``).

Thin: it composes public calls only. Modules: :mod:`.common` (model and start-state options,
JSON output, one-line errors), one module per subcommand (:mod:`.simulate`, :mod:`.orbit`,
:mod:`.design`, :mod:`.continuation` for ``continue``, :mod:`.sweep`, :mod:`.reproduce`), and
:mod:`.main` (the list of subcommands, the parser, :func:`main` and its exit codes).
"""

from .main import COMMANDS, EXIT_SIGINT, EXIT_SIGTERM, Terminated, build_parser, main
from .orbit import orbit_summary
from .simulate import default_t_end, simulate_summary

__all__ = [
    "main",
    "build_parser",
    "COMMANDS",
    "Terminated",
    "EXIT_SIGINT",
    "EXIT_SIGTERM",
    "simulate_summary",
    "default_t_end",
    "orbit_summary",
]

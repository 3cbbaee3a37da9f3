"""``python -m vibroimpact``: the same as the ``vibroimpact`` command."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())

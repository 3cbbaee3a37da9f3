"""``python -m vibroimpact.cli``: the same as the ``vibroimpact`` command."""

from .main import main

if __name__ == "__main__":
    raise SystemExit(main())

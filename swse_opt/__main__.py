"""``python -m swse_opt`` = the ``swse-opt`` command."""

from .cli import main

raise SystemExit(main())

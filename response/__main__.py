"""``python -m response``: the same as the ``dfcn-response`` console script."""

from .cli import main

raise SystemExit(main())

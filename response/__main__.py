"""``python -m response``: the same as the ``dfcn-response`` console script."""

from response.cli.commands import main

raise SystemExit(main())

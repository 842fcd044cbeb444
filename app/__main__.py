"""`python -m app` is the `rms` command line."""

from app.cli import main

raise SystemExit(main())

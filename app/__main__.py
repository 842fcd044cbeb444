"""`python -m app` is the `rms` command line."""

from app.cli import exit_main

exit_main()

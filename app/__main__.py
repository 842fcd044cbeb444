"""`python -m app` is the `rms` command line.

The stop request's handler (app/interrupt.py) comes first, before the command line's imports
(≈ 1 s): a Ctrl-C during them ends the process quietly with status 1, and a process the launcher
started ignores it from its first milliseconds on.
"""

import sys

from app import interrupt

interrupt.install_for_this_process()
try:
    from app.cli import exit_main
except KeyboardInterrupt:
    print(interrupt.said(), file=sys.stderr)
    sys.exit(interrupt.exit_status())

exit_main()

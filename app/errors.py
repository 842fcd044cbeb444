"""Every error the project raises on purpose, and the exit statuses of the command line.

One root, `RmsError`; what `rms` does with each kind is its `exit_status`:

- `BadInput` (status 2): the input cannot be used. A command-line argument (`UsageError`), a
  scenario file or override (`ScenarioError`), a value valid in type but unusable by the part it
  configures (`ConfigError`: a posture outside the joint range, an endpoint that does not
  resolve), a recording that cannot be read (`RecordingError`), or a run that refused to start
  because a core could not be built (`StartupError`).
  `str()` is the whole message, one line per problem, naming the file or option, the field, the
  bad value and what is allowed; `rms` prints it and exits, never with a traceback.
- `RunFailed` (status 1): a run that started could not complete.
- `InvalidMessage`: a message refused on the bus. The service that receives it drops and counts
  it (docs/runtime.md#inputs-validation-counters); it never reaches the command line.
"""

from __future__ import annotations

EXIT_OK = 0
"""The command did what it was asked."""
EXIT_FAILED = 1
"""The run failed: a service died or failed, the robot was safe-stopped, the plant refused a
command (docs/runtime.md#how-a-run-ends)."""
EXIT_BAD_INPUT = 2
"""Bad input or usage: one line naming what is wrong, no traceback."""


class RmsError(Exception):
    """Root of the project's errors; `exit_status` is what `rms` exits with."""

    exit_status = EXIT_FAILED


class BadInput(RmsError):
    """The input cannot be used; the message names where, what and what is allowed."""

    exit_status = EXIT_BAD_INPUT


class UsageError(BadInput):
    """A command-line argument or option that cannot be used."""


class ScenarioError(BadInput):
    """A scenario file or `--set` override that cannot be used."""


class ConfigError(BadInput, ValueError):
    """A parameter that does not fit the part it configures (raised where the part is built)."""


class RecordingError(BadInput):
    """A recording that cannot be read (not MCAP, cut short, holding no messages)."""


class StartupError(BadInput):
    """The run refused to start (a core could not be built, a service did not come up)."""


class RunFailed(RmsError):
    """A run that started could not complete."""


class InvalidMessage(RmsError, ValueError):
    """A message that must be dropped: undecodable, malformed, non-finite or implausible."""

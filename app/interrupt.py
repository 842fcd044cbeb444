"""Ctrl-C and SIGTERM: how every `rms` process ends when it is told to, within `DEADLINE_S`.

A terminal sends SIGINT to the whole process group (the launcher, the viewer, the MPC service,
the recording's writer); a service manager sends SIGTERM, to one process or to the group. The
rule of the project (docs/conventions.md#exit-statuses): the process ends within 3 s, whatever
it is doing, leaves nothing of its process group behind, closes its recording, and exits with a
status that agrees with its `metrics.json`.

`install()` sets one handler for both signals in every `rms` process, and
`faulthandler` on SIGUSR1 (`kill -USR1 PID` prints every thread's Python stack to stderr: how
a hung process is diagnosed without a debugger). What the handler does:

1. The first signal is the **stop request**: it is recorded (`requested`, `signal_name`) and a
   timer starts. Outside a `shielded()` section it also raises `KeyboardInterrupt` in the main
   thread, so whatever the process is busy with (building cores, writing figures, waiting for
   the viewer) is cut short and its `finally` clauses run. Inside `shielded()` it raises
   nothing: the section polls `requested` (the launcher's watch over a run, 50 times a second)
   and ends in order, or is cleanup that must not be cut in half (publishing `stop`, joining
   the services, closing the recording).
2. If the process has not ended `DEADLINE_S` after the request, the timer ends it: every
   descendant process is killed (SIGKILL) except the recording writers, which finish their file
   on their own when their pipe closes (app/bus/recording_process.py), and the process exits
   with `exit_status` without the interpreter's finalisation. A hang anywhere (a thread that
   will not join, a child that will not answer) therefore costs at most `DEADLINE_S`.
3. A second signal ends the process at once, the same way (a user pressing Ctrl-C twice).

Python runs the handler between any two bytecodes, also inside code whose exceptions it cannot
raise: a weakref callback (the import system's module locks have one), a `__del__`, a garbage
collection callback. There it prints "Exception ignored in …" with a traceback and drops the
`KeyboardInterrupt`, and the process would go on until the deadline kills it. `install` sets a
`sys.unraisablehook` that catches that one case: the stop request's `KeyboardInterrupt`, dropped,
is delivered again (the signal, sent to the main thread by a timer thread `REDELIVER_S` later:
the handler runs and raises it anew; if that lands in such code too, again),
and nothing is printed. Every other unraisable exception goes to the hook that was there before.

`exit_status` is what an interrupted process exits with: `EXIT_FAILED` until the work it was
asked for is done (the flight of `rms run`), then the work's own status (`set_outcome`): a run
that completed and is interrupted in its report or its replay exits 0.

A process started by the launcher (`launcher_pid`: the MPC service, the viewer) ignores
SIGINT: the launcher stops it through the bus or its pipe, in order, so that its final stats
reach the recording; it still obeys SIGTERM, and it gets SIGTERM when the launcher dies
(`PR_SET_PDEATHSIG`), so it never outlives the launcher.
"""

from __future__ import annotations

import contextlib
import ctypes
import faulthandler
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator

from app.errors import EXIT_FAILED

DEADLINE_S = 2.5
"""Longest time from the stop request to the end of the process, s (the rule's 3 s, less what
the kills and the exit take on a loaded machine)."""
WRITER_MODULE = "app.bus.recording_process"
"""The recording writers' command line names this module: they are left to finish their file."""
LAUNCHER_ENV = "RMS_LAUNCHER_PID"
"""Set by the launcher in the environment of the processes it starts: its pid."""
REDELIVER_S = 0.01
"""Delay of a dropped KeyboardInterrupt's second delivery, s (module docstring)."""
PR_SET_PDEATHSIG = 1
"""prctl(2) option: the signal this process gets when its parent thread ends."""


class _State:
    requested_at: float | None = None
    signal_name = ""
    redelivering = False
    in_unraisablehook = False
    unraisablehook = staticmethod(sys.__unraisablehook__)
    exit_status = EXIT_FAILED
    shield_depth = 0
    installed = False


_state = _State()


def install(launcher_pid: int | None = None) -> None:
    """Handle SIGINT and SIGTERM as the module docstring says; `launcher_pid`: the `rms run`
    that started this process (it stops it itself), None for a process the user started. Once
    per process: a second call changes nothing."""
    if _state.installed:
        return
    _state.installed = True
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    _state.unraisablehook = sys.unraisablehook
    sys.unraisablehook = _forward_unraisable
    signal.signal(signal.SIGTERM, _on_signal)
    if launcher_pid is None:
        signal.signal(signal.SIGINT, _on_signal)
    else:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        _die_with(launcher_pid)


def install_for_this_process() -> None:
    """`install` as the environment says: launched (by the pid in `LAUNCHER_ENV`, which is
    taken out of the environment so that this process's own children do not inherit it) or
    started by the user."""
    launcher = os.environ.pop(LAUNCHER_ENV, "")
    install(int(launcher) if launcher.isdigit() else None)


def launched_environment() -> dict[str, str]:
    """What the launcher adds to the environment of a process it starts (`install` there)."""
    return {LAUNCHER_ENV: str(os.getpid())}


def requested() -> bool:
    """A stop has been requested (SIGINT or SIGTERM arrived)."""
    return _state.requested_at is not None


def time_left_s() -> float:
    """Seconds until the deadline ends this process (inf while no stop is requested)."""
    if _state.requested_at is None:
        return float("inf")
    return DEADLINE_S - (time.monotonic() - _state.requested_at)


def signal_name() -> str:
    """The signal that requested the stop ("SIGINT", "SIGTERM"), or "" if none did."""
    return _state.signal_name


def said() -> str:
    """The line an interrupted command ends with (stderr)."""
    return f"rms: interrupted by {_state.signal_name or 'SIGINT'}"


def set_outcome(status: int) -> None:
    """The work is done: an interruption from now on exits with `status`, its own."""
    _state.exit_status = status


def exit_status() -> int:
    return _state.exit_status


@contextlib.contextmanager
def shielded() -> Iterator[None]:
    """A section the stop request does not cut short: inside it a signal is only recorded, and
    the section looks at `requested()` itself (polls it and ends in order), also after it: it is
    where Zenoh's callbacks may run on this thread, which would swallow a KeyboardInterrupt."""
    _state.shield_depth += 1
    try:
        yield
    finally:
        _state.shield_depth -= 1


def _on_signal(signum: int, _frame: object) -> None:
    if _state.redelivering:  # the request's KeyboardInterrupt, dropped: raised anew
        if _state.in_unraisablehook:
            _redeliver()  # not yet: a raise would be dropped again
            return
        _state.redelivering = False
        if _state.shield_depth == 0:
            raise KeyboardInterrupt
        return
    if requested():  # the second: at once
        _end_now(f"{signal.Signals(signum).name} again")
    _state.requested_at = time.monotonic()
    _state.signal_name = signal.Signals(signum).name
    threading.Thread(target=_deadline, name="rms-stop-deadline", daemon=True).start()
    if _state.shield_depth == 0:
        raise KeyboardInterrupt


def _forward_unraisable(unraisable: sys.UnraisableHookArgs) -> None:
    """The stop request's KeyboardInterrupt raised where Python drops it: deliver it again (the
    module docstring); anything else: the hook that was set before `install`."""
    if unraisable.exc_type is not KeyboardInterrupt or not requested():
        _state.unraisablehook(unraisable)
        return
    _state.in_unraisablehook = True
    try:
        _redeliver()
    finally:
        _state.in_unraisablehook = False


def _redeliver() -> None:
    """The signal again, to the main thread, `REDELIVER_S` from now, from a timer thread: the
    handler runs after this hook has returned, not inside it, where a raise is dropped too (a
    real signal, not `_thread.interrupt_main`, so that a blocking call is cut short as well)."""
    _state.redelivering = True
    signum = signal.Signals[_state.signal_name]
    main = threading.main_thread().ident
    threading.Timer(REDELIVER_S, signal.pthread_kill, (main, signum)).start()


def _deadline() -> None:
    time.sleep(DEADLINE_S)
    _end_now(f"still running {DEADLINE_S:g} s after {_state.signal_name}")


def _end_now(why: str) -> None:
    """Kill every descendant but the recording writers, and exit with `exit_status`."""
    import psutil

    try:
        children = psutil.Process().children(recursive=True)
    except psutil.Error:
        children = []
    for child in children:
        try:
            if not any(WRITER_MODULE in part for part in child.cmdline()):
                child.kill()
        except psutil.Error:
            pass
    print(f"rms: {why}: ended (status {_state.exit_status})", file=sys.stderr, flush=True)
    os._exit(_state.exit_status)


def _die_with(launcher_pid: int) -> None:
    """SIGTERM to this process when the launcher that started it ends (Linux); if the launcher
    is already gone, now."""
    with contextlib.suppress(OSError, AttributeError):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != launcher_pid:
        os.kill(os.getpid(), signal.SIGTERM)

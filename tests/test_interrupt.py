"""app/interrupt.py: the stop request, the shield, the deadline, launched processes; and why the
launcher polls the request instead of trusting KeyboardInterrupt (Zenoh's callbacks)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import zenoh
from runs import REPO

from app.interrupt import DEADLINE_S, LAUNCHER_ENV


def _python(code: str, env: dict[str, str] | None = None) -> subprocess.Popen:
    """`code` in a fresh interpreter, its lines on stdout."""
    return subprocess.Popen([sys.executable, "-c", textwrap.dedent(code)], cwd=REPO, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, **(env or {})})  # fmt: skip


def _said(proc: subprocess.Popen, line: str) -> None:
    assert proc.stdout is not None
    got = proc.stdout.readline().strip()
    assert got == line, (got, proc.stderr.read() if proc.poll() is not None else "")


def test_a_shielded_section_records_the_signal_and_raises_nothing() -> None:
    proc = _python("""
        import os, signal, time
        from app import interrupt
        interrupt.install()
        with interrupt.shielded():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.2)  # the handler has run: recorded, not raised
            print("requested", interrupt.requested(), interrupt.signal_name(), flush=True)
        time.sleep(0.2)  # nor after it: the section's caller looks at the request itself
        print("after", flush=True)
    """)
    _said(proc, "requested True SIGINT")
    _said(proc, "after")
    assert proc.wait(timeout=10) == 0


def test_outside_a_shield_the_signal_raises_at_once() -> None:
    proc = _python("""
        import time
        from app import interrupt
        interrupt.install()
        try:
            print("ready", flush=True)  # inside: the test signals on this line
            time.sleep(30)
        except KeyboardInterrupt:
            print("raised", interrupt.requested(), flush=True)
    """)
    _said(proc, "ready")
    proc.send_signal(signal.SIGTERM)
    _said(proc, "raised True")
    assert proc.wait(timeout=10) == 0


@pytest.mark.parametrize("where", ["a __del__", "a weakref callback"])
def test_a_signal_that_lands_where_python_drops_exceptions_still_raises(where: str) -> None:
    """The handler ran inside code whose exceptions Python only prints ("Exception ignored in"):
    the CI of 8a61ddd had SIGINT land in the import system's module-lock weakref callback, and
    the run went on until the deadline killed it. The request is delivered again, silently."""
    proc = _python(f"""
        import os, signal, time, weakref
        from app import interrupt
        interrupt.install()

        class Dropped:
            def __del__(self):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)  # the handler runs here, inside __del__ or the callback

        def callback(_ref):
            Dropped.__del__(None)

        try:
            if {where!r} == "a __del__":
                Dropped()  # dropped at once: __del__ runs
            else:
                class Target:
                    pass
                target = Target()
                ref = weakref.ref(target, callback)
                del target  # the callback runs
            print("went on", flush=True)
            time.sleep(30)
        except KeyboardInterrupt:
            print("raised", interrupt.requested(), flush=True)
    """)
    _said(proc, "went on")  # the drop itself happened: the first raise was lost
    _said(proc, "raised True")
    assert proc.wait(timeout=10) == 0
    said = proc.stderr.read()
    assert "Traceback" not in said and "Exception ignored" not in said, said


def test_a_process_that_does_not_end_is_ended_at_the_deadline_with_its_status() -> None:
    writer = [sys.executable, "-c", "import time; time.sleep(30)", "app.bus.recording_process"]
    proc = _python(f"""
        import subprocess, time
        from app import interrupt
        interrupt.install()
        interrupt.set_outcome(0)  # the work is done: an interruption keeps its status
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # not our pipes
        other = subprocess.Popen(["sleep", "30"], **quiet)
        writer = subprocess.Popen({writer!r}, **quiet)
        with interrupt.shielded():  # a hang that never looks at the request
            print(other.pid, writer.pid, flush=True)  # inside: the test signals on this line
            while True:
                time.sleep(0.05)
    """)
    assert proc.stdout is not None
    other, writer_pid = (int(p) for p in proc.stdout.readline().split())
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=10) == 0
    took = time.monotonic() - sent
    assert DEADLINE_S <= took < DEADLINE_S + 1.0, took
    assert "still running 2.5 s after SIGINT: ended (status 0)" in proc.stderr.read()
    time.sleep(0.2)
    assert not _alive(other)  # killed with it
    assert _alive(writer_pid)  # a recording writer finishes its file on its own
    os.kill(writer_pid, signal.SIGKILL)


def test_a_second_signal_ends_the_process_at_once() -> None:
    proc = _python("""
        import time
        from app import interrupt
        interrupt.install()
        with interrupt.shielded():
            print("ready", flush=True)  # inside: the test signals on this line
            while True:
                time.sleep(0.05)
    """)
    _said(proc, "ready")
    proc.send_signal(signal.SIGTERM)
    time.sleep(0.3)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    status = proc.wait(timeout=10)
    assert status == 1, (status, proc.stderr.read())
    assert time.monotonic() - sent < 1.0
    assert "SIGINT again: ended (status 1)" in proc.stderr.read()


def test_a_launched_process_leaves_ctrl_c_to_its_launcher_and_dies_with_it(
    tmp_path: Path,
) -> None:
    child_code = tmp_path / "child.py"
    child_code.write_text(
        textwrap.dedent("""
        import time
        from app import interrupt
        interrupt.install_for_this_process()
        print("child ready", flush=True)
        time.sleep(60)
    """)
    )
    launcher = _python(f"""
        import os, subprocess, sys
        env = {{**os.environ, "{LAUNCHER_ENV}": str(os.getpid())}}
        child = subprocess.Popen([sys.executable, "{child_code}"], env=env, stdout=sys.stdout,
                                 stderr=subprocess.DEVNULL)
        print(child.pid, flush=True)
        child.wait()
    """)
    assert launcher.stdout is not None
    child = int(launcher.stdout.readline())
    assert launcher.stdout.readline().strip() == "child ready"
    os.kill(child, signal.SIGINT)  # as a terminal's Ctrl-C reaches it: ignored
    time.sleep(0.3)
    assert _alive(child)
    launcher.kill()  # the launcher dies: SIGTERM to its child (PR_SET_PDEATHSIG)
    launcher.wait()
    deadline = time.monotonic() + 5.0
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child)


def test_zenoh_swallows_a_keyboard_interrupt_raised_in_a_callback_on_the_publishing_thread(
    ) -> None:  # fmt: skip
    """Why the launcher polls the stop request: a sample published in a session is handed to
    the session's own subscribers in the publisher's thread, and zenoh-python catches and logs
    what the callback raises. A Ctrl-C that Python turns into KeyboardInterrupt while the main
    thread runs such a callback never reaches the code around `put`."""
    config = zenoh.Config()
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
    session = zenoh.open(config)
    calls = []

    def callback(_sample: zenoh.Sample) -> None:
        calls.append(1)
        raise KeyboardInterrupt  # as the signal handler would, at this moment

    try:
        subscriber = session.declare_subscriber(
            "rms/test/swallow", zenoh.handlers.Callback(callback, indirect=False)
        )
        session.put("rms/test/swallow", b"x")  # returns: the interrupt is gone
        assert calls == [1]
        subscriber.undeclare()
    finally:
        session.close()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as stat:  # a zombie is not alive
        return stat.read().split(")")[-1].split()[0] != "Z"


def test_an_error_after_the_stop_request_is_the_interrupt_s_not_a_traceback() -> None:
    """A library whose C code the KeyboardInterrupt cut short raises its own error (matplotlib's
    Agg renderer writing a run's figures: "ValueError: Invalid bounding box", seen in CI): after
    the stop request `rms` ends with the interrupt's status and line; before it, an error is
    still a bug and its traceback shows."""
    code = """
        import os, signal, sys, time
        from app import cli, interrupt

        def command(args):
            if sys.argv[1] == "requested":
                with interrupt.shielded():  # the request recorded, nothing raised yet
                    os.kill(os.getpid(), signal.SIGINT)
                    time.sleep(0.2)
            raise ValueError("Invalid bounding box")

        cli.COMMANDS["report"] = command
        interrupt.install()
        sys.argv[1:] = sys.argv[1:2]
        print("status", cli.main(["report", "runs/nothing"]), flush=True)
    """
    for case, status in (("requested", 1), ("not", None)):
        proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code), case], cwd=REPO,
                              capture_output=True, text=True, timeout=30)  # fmt: skip
        if status is None:
            assert proc.returncode != 0 and "ValueError: Invalid bounding box" in proc.stderr
        else:
            assert proc.stdout.strip() == f"status {status}", proc.stdout + proc.stderr
            assert "Traceback" not in proc.stderr and "interrupted by SIGINT" in proc.stderr

"""The run key and the tags (app/bus/auth.py): where a process gets its key, what is refused."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from runs import REPO

from app.bus.auth import (
    KEY_ENV,
    TAG_BYTES,
    RunKey,
    RunKeyError,
    given_key,
    launcher_key,
    read_key_file,
    service_key,
)

PAYLOAD = b"\x8f\xa4tick\x05" + bytes(370)


def _key_file(path, key: RunKey, mode: int = 0o600):
    path.write_text(key.hex() + "\n")
    path.chmod(mode)
    return path


def test_a_tag_depends_on_the_key_the_key_expression_and_every_byte_of_the_payload():
    key = RunKey.generate()
    signer = key.signer("rms/run/planner/command")
    tag = signer.tag(PAYLOAD)
    assert len(tag) == TAG_BYTES and signer.genuine(PAYLOAD, tag)
    flipped = bytes([PAYLOAD[0] ^ 1]) + PAYLOAD[1:]
    assert not signer.genuine(flipped, tag)
    assert not signer.genuine(PAYLOAD, b"") and not signer.genuine(PAYLOAD, tag[:-1])
    assert not key.signer("rms/run/washout/reference").genuine(PAYLOAD, tag)
    assert not key.signer("rms/other/planner/command").genuine(PAYLOAD, tag)
    assert not RunKey.generate().signer("rms/run/planner/command").genuine(PAYLOAD, tag)
    again = RunKey.from_hex(key.hex(), "test").signer("rms/run/planner/command")
    assert again.genuine(PAYLOAD, tag)  # the same key in another process tags alike


def test_the_secret_never_shows_in_repr():
    key = RunKey.generate()
    assert key.hex() not in repr(key) and key.hex() not in repr(key.signer("rms/x/control"))


@pytest.mark.parametrize("text", ["", "abc", "zz" * 32, "00" * 31, "00" * 33])
def test_a_key_that_is_not_64_hex_digits_is_refused_naming_where_it_came_from(text):
    with pytest.raises(RunKeyError, match=r"^RMS_RUN_KEY: not a run key \(must be 64 hex digits"):
        RunKey.from_hex(text, KEY_ENV)


def test_a_key_file_others_may_read_is_refused(tmp_path):
    path = _key_file(tmp_path / "run.key", RunKey.generate(), 0o644)
    with pytest.raises(RunKeyError, match=r"run.key: mode 0644, must be readable by its owner"):
        read_key_file(path)
    path.chmod(0o600)
    assert read_key_file(path).hex() == path.read_text().strip()


def test_a_missing_key_file_is_an_error_naming_it(tmp_path):
    with pytest.raises(RunKeyError, match=r"nosuch.key: cannot read the run key \(No such file"):
        read_key_file(tmp_path / "nosuch.key")


def test_the_environment_wins_over_the_key_file_and_nothing_given_is_none(tmp_path):
    from_file, from_env = RunKey.generate(), RunKey.generate()
    path = str(_key_file(tmp_path / "run.key", from_file))
    assert given_key(path, {}).hex() == from_file.hex()
    assert given_key(path, from_env.environment()).hex() == from_env.hex()
    assert given_key(None, {}) is None


def test_the_launcher_makes_a_fresh_key_per_run_unless_services_run_elsewhere(monkeypatch):
    monkeypatch.delenv(KEY_ENV, raising=False)
    assert launcher_key(None, elsewhere=False).hex() != launcher_key(None, elsewhere=False).hex()
    with pytest.raises(RunKeyError, match="must share the run key: set bus.key_file"):
        launcher_key(None, elsewhere=True)
    with pytest.raises(RunKeyError, match="no run key: set bus.key_file"):
        service_key(None)


def test_rms_service_without_a_key_exits_2_with_one_line():
    env = {k: v for k, v in os.environ.items() if k != KEY_ENV}
    done = subprocess.run([sys.executable, "-m", "app", "service", "planner",
                           "scenarios/overhead.toml"], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith("rms service: no run key: set bus.key_file"), lines


def test_a_scenario_naming_a_key_file_others_may_read_exits_2_naming_field_and_file(tmp_path):
    path = _key_file(tmp_path / "lab.key", RunKey.generate(), 0o640)
    done = subprocess.run([sys.executable, "-m", "app", "check", "scenarios/overhead.toml",
                           "--set", f"bus.key_file={path}"], cwd=REPO, capture_output=True,
                          text=True, timeout=60)  # fmt: skip
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "bus.key_file" in lines[0] and "lab.key: mode 0640" in lines[0], lines

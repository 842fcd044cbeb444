"""Who may speak on a run's bus: the run key, and the tag every sample carries (docs/security.md).

A run has one secret key of `KEY_BYTES` random bytes. The launcher makes a fresh one for every
run unless `bus.key_file` names one (services on other machines must share it), and hands it to
the service processes it starts in their environment (`RMS_RUN_KEY`, hex): never on a command
line, which `ps` shows to every user of the machine.

Every sample a shell publishes carries a tag as its Zenoh attachment:

    k_topic = BLAKE2b(key = run key, "rms/<run>/<topic>")        (32 bytes, once per topic)
    tag     = BLAKE2b(key = k_topic, payload)                     (TAG_BYTES, every sample)

BLAKE2b in keyed mode is a MAC (RFC 7693 §2.9; Python's `hashlib` documents it as a faster
replacement for HMAC): on a 384-byte command it takes half the time of HMAC-SHA256 here (1.2–1.5
against 2.5–3.2 µs, both from a prepared keyed state, measured side by side under load). A receiver
recomputes the tag and compares in constant time (`hmac.compare_digest`); a sample whose tag
differs or is missing is foreign: counted, never decoded. The key never travels on the bus, so
a peer that can only listen learns the payloads (they are not secret) and their tags, and still
cannot tag any other payload; with one key per topic and run, a genuine sample is genuine only
on its own key expression. A genuine sample replayed there is refused by the receiver's tick
guard (pipeline topics) or stamp guard (control, stats; app/messages.py).
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
import stat
from collections.abc import Mapping
from pathlib import Path

from app.errors import ConfigError

KEY_ENV = "RMS_RUN_KEY"
"""The environment variable that hands a service process the run key, as hex digits."""
KEY_BYTES = 32
TAG_BYTES = 16
"""128-bit tags: a forger's chance per sample is 2⁻¹²⁸."""


class RunKeyError(ConfigError):
    """A run key that cannot be used; the message names where it came from and why."""


class Signer:
    """Tags and checks the samples of one key expression (see the module docstring)."""

    __slots__ = ("_keyed",)

    def __init__(self, topic_key: bytes) -> None:
        self._keyed = hashlib.blake2b(key=topic_key, digest_size=TAG_BYTES)
        """The MAC with its key block absorbed: each tag copies it (a fifth cheaper than
        keying anew)."""

    def tag(self, payload: bytes) -> bytes:
        mac = self._keyed.copy()
        mac.update(payload)
        return mac.digest()

    def genuine(self, payload: bytes, tag: bytes) -> bool:
        """Whether `tag` is this key expression's tag of `payload` (constant-time compare)."""
        return hmac.compare_digest(self.tag(payload), tag)


class RunKey:
    """The secret of one run. Its `repr` never shows the secret."""

    __slots__ = ("_secret",)

    def __init__(self, secret: bytes) -> None:
        if len(secret) != KEY_BYTES:
            raise RunKeyError(f"run key of {len(secret)} bytes, must be {KEY_BYTES}")
        self._secret = secret

    @classmethod
    def generate(cls) -> RunKey:
        return cls(secrets.token_bytes(KEY_BYTES))

    @classmethod
    def from_hex(cls, text: str, where: str) -> RunKey:
        """The key written as hex digits (surrounding white space ignored); `where` names the
        source in the error."""
        digits = text.strip()
        try:
            secret = bytes.fromhex(digits)
        except ValueError:
            secret = b""
        if len(secret) != KEY_BYTES:
            raise RunKeyError(
                f"{where}: not a run key (must be {2 * KEY_BYTES} hex digits; make one with "
                f"`openssl rand -hex {KEY_BYTES}`)"
            )
        return cls(secret)

    def hex(self) -> str:
        return self._secret.hex()

    def signer(self, key_expr: str) -> Signer:
        """The signer of the samples on `key_expr` (`rms/<run>/<topic>`)."""
        digest = hashlib.blake2b(key_expr.encode(), key=self._secret, digest_size=KEY_BYTES)
        return Signer(digest.digest())

    def environment(self) -> dict[str, str]:
        """What to add to a service process's environment to hand it this key."""
        return {KEY_ENV: self.hex()}

    def __repr__(self) -> str:
        return "RunKey(<secret>)"


def read_key_file(path: str | Path) -> RunKey:
    """The key in `path` (hex digits); refused unless only its owner may read it (mode 0600)."""
    path = Path(path)
    try:
        mode = path.stat().st_mode
        text = path.read_text(encoding="ascii")
    except (OSError, UnicodeDecodeError) as err:
        why = getattr(err, "strerror", None) or err
        raise RunKeyError(f"{path}: cannot read the run key ({why})") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise RunKeyError(
            f"{path}: mode {stat.S_IMODE(mode):04o}, must be readable by its owner only "
            f"(chmod 600 {path})"
        )
    return RunKey.from_hex(text, str(path))


def given_key(key_file: str | None, environ: Mapping[str, str] = os.environ) -> RunKey | None:
    """The run key this process was given: `RMS_RUN_KEY` in its environment (from the launcher
    that started it), else the file `key_file` (`bus.key_file`), else None."""
    text = environ.get(KEY_ENV)
    if text:
        return RunKey.from_hex(text, KEY_ENV)
    if key_file:
        return read_key_file(key_file)
    return None


def launcher_key(key_file: str | None, elsewhere: bool) -> RunKey:
    """The key of a run the launcher starts: the one it was given (`given_key`), else a fresh
    one; `elsewhere`: some services run elsewhere and can only share a given key."""
    key = given_key(key_file)
    if key is not None:
        return key
    if elsewhere:
        raise RunKeyError(
            "services that run elsewhere (--only, rms service) must share the run key: set "
            "bus.key_file to a file of the key that each machine holds (docs/security.md)"
        )
    return RunKey.generate()


def service_key(key_file: str | None) -> RunKey:
    """The key of a service started by hand (`rms service`): the one it was given, or an error."""
    key = given_key(key_file)
    if key is None:
        raise RunKeyError(
            "no run key: set bus.key_file to the file of the run's key (the launcher's "
            f"bus.key_file), or start the service from rms run, which hands it {KEY_ENV}"
        )
    return key

"""Loopback by default, and TLS for lab networks (docs/security.md)."""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path

import psutil
import pytest
import zenoh
from runs import OnceAt, run_pipeline

from app.bus.config import BusConfig
from app.bus.session import free_port, open_session
from app.viewer.live import start_live_viewer

LOOPBACK = {"127.0.0.1", "::1"}


def _listening(pid: int) -> list[tuple[str, int]]:
    procs = [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]
    return [(c.laddr.ip, c.laddr.port) for p in procs for c in p.net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN]  # fmt: skip


@pytest.mark.parametrize("layout", ["inline", "processes"])
def test_every_listening_socket_of_a_default_run_is_on_loopback(tmp_path, layout):
    seen: list[tuple[str, int]] = []
    look = OnceAt(0.5, lambda _state: seen.extend(_listening(os.getpid())))
    run = run_pipeline(tmp_path, "overhead", ("duration_s=1",), layout=layout, monitor=look)
    assert run.result.completed
    assert seen, "no listening socket found: the run has at least the launcher's"
    assert {ip for ip, _ in seen} <= LOOPBACK, seen


def test_viewer_binds_to_loopback_by_default():
    bus = BusConfig(run="viewer-sec")
    viewer = start_live_viewer(bus, port=free_port())
    try:
        port = viewer.server.get_port()
        mine = [ip for ip, p in _listening(os.getpid()) if p == port]
        assert mine and set(mine) <= LOOPBACK, mine
        assert viewer.url.startswith("http://127.0.0.1:")
    finally:
        viewer.close()


def _openssl(*args: str, cwd: Path) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


@pytest.fixture(scope="module")
def certificates(tmp_path_factory) -> Path:
    """A throwaway CA and a server certificate for localhost / 127.0.0.1, signed by it."""
    d = tmp_path_factory.mktemp("pki")
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out",
             "ca.pem", "-days", "1", "-subj", "/CN=rms-test-ca", cwd=d)  # fmt: skip
    _openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "server.key", "-out",
             "server.csr", "-subj", "/CN=localhost", cwd=d)  # fmt: skip
    (d / "san.ext").write_text("subjectAltName=DNS:localhost,IP:127.0.0.1\n")
    _openssl("x509", "-req", "-in", "server.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
             "-CAcreateserial", "-out", "server.pem", "-days", "1", "-extfile", "san.ext",
             cwd=d)  # fmt: skip
    return d


def _tls_file(path: Path, tls: dict) -> str:
    path.write_text(json.dumps({"transport": {"link": {"tls": tls}}}))
    return str(path)


def _exchange(listener: BusConfig, talker: BusConfig, timeout_s: float = 3.0) -> list[bytes]:
    got: list[bytes] = []
    a = open_session(listener)
    try:
        sub = a.declare_subscriber("rms/tls/ping", lambda s: got.append(s.payload.to_bytes()))
        try:
            b = open_session(talker)
        except zenoh.ZError:
            return got
        try:
            pub = b.declare_publisher("rms/tls/ping")
            deadline = time.monotonic() + timeout_s
            while not got and time.monotonic() < deadline:
                pub.put(b"ping")
                time.sleep(0.1)
        finally:
            b.close()
        sub.undeclare()
    finally:
        a.close()
    return got


def test_tls_sessions_exchange_and_one_without_the_ca_cannot(certificates, tmp_path):
    d = certificates
    endpoint = f"tls/localhost:{free_port()}"
    server = _tls_file(tmp_path / "server.json5", {
        "listen_certificate": str(d / "server.pem"), "listen_private_key": str(d / "server.key"),
        "root_ca_certificate": str(d / "ca.pem"),
    })  # fmt: skip
    client = _tls_file(tmp_path / "client.json5", {"root_ca_certificate": str(d / "ca.pem")})
    listener = BusConfig(run="tls", listen=[endpoint], zenoh_config=server)
    trusted = BusConfig(run="tls", listen=["tcp/127.0.0.1:0"], connect=[endpoint],
                        zenoh_config=client)  # fmt: skip
    got = _exchange(listener, trusted)
    assert got and set(got) == {b"ping"}
    stranger = BusConfig(run="tls", listen=["tcp/127.0.0.1:0"], connect=[endpoint])
    assert _exchange(listener, stranger, timeout_s=2.0) == []

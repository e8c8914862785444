"""The private meshcat server and its connection: loopback only, timeouts, clean stop."""

from __future__ import annotations

import time
from pathlib import Path

import pytest

import fracpin as fp
from _viz_helpers import free_port, listening_addresses, running
from fracpin.viz.server import LOOPBACK, Connection, MeshcatServer


@pytest.fixture
def server():
    server = MeshcatServer(timeout=30.0)
    yield server
    server.stop()


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")
def test_server_binds_loopback_and_stops_quickly(server: MeshcatServer) -> None:
    """Both sockets listen on 127.0.0.1; SIGTERM ends the process within a second or two."""
    assert server.zmq_url.startswith(f"tcp://{LOOPBACK}:")
    assert server.web_url.startswith(f"http://{LOOPBACK}:")
    assert sorted(listening_addresses(server.pid)) == [LOOPBACK, LOOPBACK]
    start = time.perf_counter()
    server.stop()
    assert time.perf_counter() - start < 3.0
    assert not running(server.pid)
    assert not server.alive()


def test_connection_asks_the_server_for_its_page(server: MeshcatServer) -> None:
    """A connection learns the web URL from the server it reaches."""
    connection = Connection(server.zmq_url, timeout=5.0, alive=server.alive)
    assert connection.web_url == server.web_url
    assert connection.request([b"url"]) == server.web_url.encode()
    connection.close()
    with pytest.raises(fp.ViewerError, match="not connected"):
        connection.request([b"url"])


def test_connection_times_out_without_a_server() -> None:
    """Nobody at the address: ViewerError after about the timeout, not a hang."""
    start = time.perf_counter()
    with pytest.raises(fp.ViewerError, match=r"within 0\.3 s") as info:
        Connection(f"tcp://127.0.0.1:{free_port()}", timeout=0.3)
    assert 0.25 < time.perf_counter() - start < 2.0
    assert info.value.timeout == pytest.approx(0.3)


def test_connection_fails_at_once_when_the_server_is_known_gone() -> None:
    """With alive() False the request gives up at the first check, long before the timeout."""
    start = time.perf_counter()
    with pytest.raises(fp.ViewerError):
        Connection(f"tcp://127.0.0.1:{free_port()}", timeout=30.0, alive=lambda: False)
    assert time.perf_counter() - start < 1.0

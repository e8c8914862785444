"""The meshcat server that a :class:`~fracpin.viz.MeshcatViewer` owns, and its connection.

:class:`MeshcatServer` runs meshcat's ZeroMQ-to-websocket bridge in a
subprocess (``python -m fracpin.viz.server``) whose web server and ZeroMQ
socket both listen on 127.0.0.1 only: meshcat's own ``meshcat-server``
binds its web server to every interface. The subprocess stops on SIGTERM
and when the Python process that started it ends (it watches its parent).

:class:`Connection` is a ZeroMQ REQ socket with a timeout on every request,
so a server that does not answer raises :class:`~fracpin.errors.ViewerError`
instead of blocking.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import zmq

from ..errors import ParameterError, ViewerError

#: The only address the server listens on.
LOOPBACK = "127.0.0.1"


class Connection:
    """A ZeroMQ REQ socket to a meshcat server, with timeouts on every request.

    Args:
        zmq_url: Address of the server, e.g. ``"tcp://127.0.0.1:6000"``.
        timeout: How long a request may wait for its answer [s].
        alive: Returns False once the server is known to be gone (a request
            then fails at once instead of at the timeout).

    Raises:
        ViewerError: Bad address, or no answer to the first request (the page URL).
    """

    def __init__(
        self, zmq_url: str, timeout: float, alive: Callable[[], bool] | None = None
    ) -> None:
        self.zmq_url = zmq_url
        self.timeout = timeout
        self._alive = alive
        self._socket: zmq.Socket[bytes] | None = None
        self._open()
        self.web_url = self.request([b"url"], timeout).decode("utf-8", "replace")
        self._open()  # meshcat's own client reconnects after asking for the URL too

    def _open(self) -> None:
        self.close()
        socket: zmq.Socket[bytes] = zmq.Context.instance().socket(zmq.REQ)
        socket.setsockopt(zmq.LINGER, 0)
        try:
            socket.connect(self.zmq_url)
        except zmq.ZMQError as exc:
            socket.close(linger=0)
            raise ViewerError(
                f"cannot use zmq_url {self.zmq_url!r}: {exc}; expected e.g. 'tcp://127.0.0.1:6000'",
                zmq_url=self.zmq_url,
            ) from exc
        self._socket = socket

    def request(self, frames: list[bytes], timeout: float | None = None) -> bytes:
        """Send ``frames`` and return the reply, or raise :class:`ViewerError` on timeout."""
        if self._socket is None:
            raise ViewerError(
                f"the meshcat server at {self.zmq_url} is not connected", zmq_url=self.zmq_url
            )
        wait = self.timeout if timeout is None else timeout
        deadline = time.monotonic() + wait
        socket = self._socket
        try:
            for event in (zmq.POLLOUT, zmq.POLLIN):
                while not socket.poll(100, event):
                    if time.monotonic() > deadline or not (self._alive is None or self._alive()):
                        self.close()
                        raise ViewerError(
                            f"no meshcat server answered at {self.zmq_url} within {wait:g} s"
                            " (start one with MeshcatViewer(robot) or check zmq_url)",
                            zmq_url=self.zmq_url,
                            timeout=wait,
                        )
                if event == zmq.POLLOUT:
                    socket.send_multipart(frames)
            return socket.recv()
        except zmq.ZMQError as exc:
            self.close()
            raise ViewerError(f"meshcat server at {self.zmq_url}: {exc}") from exc

    def close(self) -> None:
        """Close the socket (idempotent); later requests raise :class:`ViewerError`."""
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None


class MeshcatServer:
    """A private meshcat server subprocess bound to 127.0.0.1 (see :func:`serve`).

    Args:
        timeout: How long to wait for the server to print its addresses [s].

    Attributes:
        zmq_url: Its ZeroMQ address (``tcp://127.0.0.1:PORT``).
        web_url: Its page (``http://127.0.0.1:PORT/static/``).
        start_time: Seconds it took to start.

    Raises:
        ViewerError: It exited or did not start within ``timeout``.
    """

    def __init__(self, timeout: float) -> None:
        src = str(Path(__file__).resolve().parents[2])  # the folder that holds fracpin
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
        self._log: IO[bytes] = tempfile.TemporaryFile()  # noqa: SIM115 - closed in stop()
        started = time.perf_counter()
        self.process = subprocess.Popen(
            [sys.executable, "-u", "-m", "fracpin.viz.server", "--parent", str(os.getpid())],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._log,
            env=env,
        )
        try:
            urls = self._read_urls(timeout)
        except BaseException:
            self.stop()
            raise
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]
        self.start_time = time.perf_counter() - started

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return self.process.pid

    def alive(self) -> bool:
        """True while the server process runs."""
        return self.process.poll() is None

    def _read_urls(self, timeout: float) -> dict[str, str]:
        assert self.process.stdout is not None
        stream, buffer = self.process.stdout, b""
        urls: dict[str, str] = {}
        deadline = time.monotonic() + timeout
        os.set_blocking(stream.fileno(), False)
        while len(urls) < 2:
            if self.process.poll() is not None or time.monotonic() > deadline:
                self._log.seek(0)
                tail = self._log.read()[-400:].decode("utf-8", "replace").strip()
                raise ViewerError(
                    f"the meshcat server did not start within {timeout:g} s"
                    + (f": {tail.splitlines()[-1]}" if tail else ""),
                    exit_code=self.process.poll(),
                )
            chunk = stream.read()
            if not chunk:
                time.sleep(0.02)
                continue
            buffer += chunk
            for line in buffer.decode("utf-8", "replace").splitlines():
                key, _, value = line.partition("=")
                if key in ("zmq_url", "web_url") and value:
                    urls[key] = value.strip()
        return urls

    def stop(self) -> None:
        """Terminate the server and wait for it (kill after 5 s)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()
        self._log.close()


def connect(
    zmq_url: str | None, server: bool, timeout: float
) -> tuple[Connection | None, MeshcatServer | None]:
    """The connection (and the private server) a viewer uses.

    Args:
        zmq_url: Address of a running server, or ``None`` to start a private one.
        server: With ``zmq_url=None``, ``False`` starts none (no connection either).
        timeout: How long to wait for an answer [s] (a private server gets at least 20 s
            to start).

    Raises:
        ParameterError: ``zmq_url`` is not a string.
        ViewerError: The server did not start or does not answer within ``timeout``.
    """
    if zmq_url is not None:
        if not isinstance(zmq_url, str):
            raise ParameterError(
                f"zmq_url must be a string such as 'tcp://127.0.0.1:6000', got {zmq_url!r}",
                name="zmq_url",
                value=zmq_url,
            )
        return Connection(zmq_url, timeout), None
    if not server:
        return None, None
    private = MeshcatServer(timeout=max(timeout, 20.0))
    try:
        return Connection(private.zmq_url, timeout, alive=private.alive), private
    except BaseException:
        private.stop()
        raise


def shutdown(connection: Connection | None, server: MeshcatServer | None) -> None:
    """Close ``connection`` and stop ``server`` (either may be None)."""
    if connection is not None:
        connection.close()
    if server is not None:
        server.stop()


def serve(argv: list[str] | None = None) -> None:
    """Run a meshcat server bound to 127.0.0.1 until SIGTERM or the parent process ends."""
    import argparse
    import signal

    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    parser = argparse.ArgumentParser(prog="python -m fracpin.viz.server")
    parser.add_argument("--parent", type=int, default=None, help="stop when this process ends")
    args = parser.parse_args(argv)

    class LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen

            def listen_on_loopback(port: int, address: str = LOOPBACK, **kwargs: Any) -> Any:
                return listen(port, address=LOOPBACK, **kwargs)

            app.listen = listen_on_loopback
            return app

    bridge = LoopbackBridge(host=LOOPBACK)
    loop = tornado.ioloop.IOLoop.current()

    def watch_parent() -> None:
        if args.parent is not None and os.getppid() != args.parent:
            loop.stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 500).start()
    signal.signal(signal.SIGTERM, lambda *_: loop.add_callback_from_signal(loop.stop))
    print(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}", flush=True)
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - nobody reads the pipe any more
    with contextlib.suppress(KeyboardInterrupt):
        loop.start()


if __name__ == "__main__":
    serve()

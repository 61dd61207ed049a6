"""``terra app``'s server: Voilà on 127.0.0.1, stopped cleanly by Ctrl-C or SIGTERM.

:func:`serve` runs a Voilà server on a page until its loop stops; :func:`check_port`
refuses a taken port at once. The command itself is ``terra.cli``'s.
"""

import signal
import sys

#: The app's port when --port is not given (Voilà's own; the next free one if taken).
APP_PORT = 8866
#: The app's only address: this machine (the page runs the model for whoever reaches it).
APP_HOST = "127.0.0.1"
#: A kernel no page is connected to is shut down after this long idle [s].
APP_IDLE = 600


def serve(server, page, args):
    """Run Voilà's ``server`` on ``page`` until its loop is stopped; the exit status."""
    from tornado.ioloop import IOLoop   # lazy: Voilà's server loop (tornado comes with it)

    server.initialize([str(page), f"--port={args.port or APP_PORT}",
                       f"--Voila.ip={APP_HOST}", f"--Voila.port_retries={0 if args.port else 50}",
                       "--VoilaConfiguration.strip_sources=True",
                       "--VoilaConfiguration.show_tracebacks=False",
                       # the kernels' channels on Unix sockets, not TCP ports
                       "--KernelManager.transport=ipc",
                       # a page closed without a word (a crash, a lost network) leaves its
                       # kernel: shut down after APP_IDLE s without a page
                       f"--MappingKernelManager.cull_idle_timeout={APP_IDLE}",
                       "--MappingKernelManager.cull_interval=60"]
                      + ["--no-browser"] * args.no_browser)
    # jupyter_server gives tornado its websocket ping timeout in ms where tornado reads s,
    # and tornado warns on every page; equal to the ping interval (30 s) it has no cause
    server.tornado_settings = {**server.tornado_settings, "ws_ping_timeout": 30_000}
    stopped = []

    def stop(signum, frame):
        # once: a second signal is ignored, so it cannot cut the kernels' shutdown short
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, signal.SIG_IGN)
        stopped.append(signum)
        loop = IOLoop.current()             # the loop Voilà runs (or is about to run)
        loop.asyncio_loop.call_soon_threadsafe(loop.stop)

    # after initialize, which installs Voilà's own SIGTERM handler; Ctrl-C the same way
    previous = {number: signal.signal(number, stop) for number in (signal.SIGINT, signal.SIGTERM)}
    IOLoop.current().add_callback(lambda: print(
        f"terra app: http://{APP_HOST}:{server.port}/ (Ctrl-C to stop)", file=sys.stderr))
    try:
        server.start()          # returns once the loop has stopped and the kernels are shut
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
    if not stopped:
        return 0
    how = "interrupted" if stopped[0] == signal.SIGINT else "terminated (SIGTERM)"
    print(f"terra app: {how}; the server and its kernels are stopped", file=sys.stderr)
    return 128 + stopped[0]


def check_port(port):
    """Refuse a taken port at once (Voilà would only log it and exit)."""
    import socket

    with socket.socket() as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)   # as the server binds
        try:
            probe.bind((APP_HOST, port))
        except OSError as err:
            raise OSError(f"--port {port}: {APP_HOST}:{port} is taken ({err.strerror}); "
                          "allowed: a free port, or leave --port out") from None

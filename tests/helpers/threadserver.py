"""A test's server in a thread of its own, the one harness the log
streams' servers (logutil.Server) and the flash tests' peers (flashpeers)
are made on: what it does is its ``serve()``; an exception there is kept
for the test (``error``, returned by ``join()``), ``finish()`` runs after
it whatever happened, and ``close()`` (or leaving a ``with``) asks it to
stop (``stop``) and waits for the thread."""
import threading


class ThreadServer:
    def __init__(self):
        self.thread = threading.Thread(target=self._main, daemon=True)
        self.error = None
        self.stop = threading.Event()

    def start(self):
        self.thread.start()
        return self

    def serve(self):
        raise NotImplementedError

    def finish(self):
        """After serve(), whatever happened: close what it served on."""

    def _main(self):
        try:
            self.serve()
        except Exception as e:  # kept for the test that looks at it
            self.error = e
        finally:
            self.finish()

    def join(self, timeout=10):
        """Wait for serve() to end by itself; its error, if any."""
        self.thread.join(timeout)
        assert not self.thread.is_alive(), "server thread still running"
        return self.error

    def close(self, timeout=20):
        self.stop.set()
        self.interrupt()
        self.thread.join(timeout=timeout)

    def interrupt(self):
        """What close() does to make serve() return (besides `stop`)."""

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()

"""
Build FIS tables in a helper process, so that a live change does not stall the control.

A new FIS costs 5-20 ms of Python to build (the table's fit and the stability check on
20001 points). In the controller node that runs in the parameter thread, and a Python
thread runs only while it holds the interpreter: the control thread, which needs the
interpreter when its joint state comes, then waits up to a switch interval per slice, and
longer when the machine preempts it. :class:`FisBuildProcess` sends the config to a helper
process and waits on the pipe, which holds nothing; the built table comes back pickled
(~16 kB, ~40 us to unpickle) and is kept in :func:`~.table.build`'s cache, where the
``MamdaniFis`` of the change finds it.

The helper is ``python -m tde_fuzzy_controller.fuzzy.build_process`` with pickles on its
stdin and stdout (not multiprocessing's spawn, which would import the parent's main
script again). It starts at the first build (a node that is never retuned starts none),
and that build waits for it to answer (its start-up, ~0.2 s here), on the pipe: building
here instead held the control thread up to 4 ms (measured, ``bench --sections tuning``).
A helper that does not answer within ``start_timeout``, or dies, is stopped and the build
is done in the calling thread, so a change never fails because of the helper; a lost
helper is started once more; after a second loss every build stays in the calling thread.
Failures come back as the FisError the build raised.
"""

from __future__ import annotations

from multiprocessing.connection import Connection
import os
import signal
import subprocess
import sys
import threading

from tde_fuzzy_controller.fuzzy.config import FisConfig
from tde_fuzzy_controller.fuzzy.table import build

__all__ = ['FisBuildProcess']

#: Helper starts allowed (the first, and one after a loss).
MAX_STARTS = 2


def serve(requests: Connection, answers: Connection) -> None:
    """Build each config received; answer ('ok', built) or ('error', exception), until None."""
    while True:
        try:
            config = requests.recv()
        except (EOFError, OSError):
            return
        if config is None:
            return
        try:
            answer = ('ok', build(config))
        except Exception as err:   # sent back, to be raised where the change was made
            answer = ('error', err)
        try:
            answers.send(answer)
        except OSError:            # the node closed its end: nobody is waiting
            return


class FisBuildProcess:
    """
    A helper process that builds FIS tables (see the module docstring).

    ``timeout``: how long :meth:`build` waits for the helper's answer before it builds in
    the calling thread instead, s; ``start_timeout``: the same for a helper just started
    (its imports), s.
    """

    def __init__(self, timeout: float = 5.0, start_timeout: float = 10.0):
        self._timeout = timeout
        self._start_timeout = start_timeout
        self._lock = threading.Lock()
        self._process: subprocess.Popen | None = None
        self._send: Connection | None = None
        self._recv: Connection | None = None
        self._ready = False
        self._starts = 0
        self.remote_builds = 0      # builds done by the helper
        self.local_builds = 0       # builds done in the calling thread

    @property
    def running(self) -> bool:
        """Return whether a helper process runs."""
        return self._process is not None and self._process.poll() is None

    def ready(self, timeout: float = 0.0) -> bool:
        """Return whether the helper runs and has answered, waiting up to ``timeout`` s."""
        with self._lock:
            if self._process is None:
                return False
            try:
                return self._started(timeout)
            except (EOFError, OSError):
                return False

    def build(self, config: FisConfig) -> None:
        """
        Build ``config``'s table (into :func:`~.table.build`'s cache); raise its FisError.

        ``config`` must pass :func:`~.config.check_structure`. Nothing happens for a config
        already in the cache.
        """
        if build.cached(config):
            return
        lost = False
        with self._lock:
            if self._process is None and self._starts < MAX_STARTS:
                self._start()
            if self._process is not None:
                if self._remote(config):
                    return
                lost = True
        if lost:
            self.close()   # another one starts at the next build, while starts are left
        self.local_builds += 1
        build(config)

    def close(self) -> None:
        """Stop the helper (idempotent)."""
        with self._lock:
            process, send, recv = self._process, self._send, self._recv
            self._process = self._send = self._recv = None
            self._ready = False
        if process is None:
            return
        try:
            send.send(None)
        except (OSError, ValueError):
            pass
        for conn in (send, recv):
            conn.close()
        try:
            process.wait(timeout=2.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=2.0)

    def _start(self) -> None:
        self._starts += 1
        # start_new_session: a Ctrl-C to the node's process group does not reach it; the
        # node stops it (and it ends by itself when its stdin closes).
        process = subprocess.Popen(
            [sys.executable, '-m', 'tde_fuzzy_controller.fuzzy.build_process'],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, start_new_session=True,
            env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
        self._send = Connection(os.dup(process.stdin.fileno()), readable=False)
        self._recv = Connection(os.dup(process.stdout.fileno()), writable=False)
        process.stdin.close()
        process.stdout.close()
        self._process = process
        # Ready once it answers a first request (its imports are done by then).
        self._send.send(FisConfig.paper())

    def _started(self, timeout: float) -> bool:
        """Take the answer to the first request if it comes within ``timeout`` s (lock held)."""
        if not self._ready and self._recv.poll(timeout):
            self._recv.recv()                     # its imports are done
            self._ready = True
        return self._ready

    def _remote(self, config: FisConfig) -> bool:
        """Build in the helper; False if it did not answer (the caller stops it)."""
        try:
            if not self._started(self._start_timeout):
                raise TimeoutError
            self._send.send(config)
            if not self._recv.poll(self._timeout):
                raise TimeoutError
            status, value = self._recv.recv()
        except (EOFError, OSError, TimeoutError):
            return False
        if status == 'error':
            raise value
        build.remember(config, value)
        self.remote_builds += 1
        return True


def main() -> None:
    """Serve builds on stdin/stdout (the helper's entry point)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    requests = Connection(os.dup(0), writable=False)
    answers = Connection(os.dup(1), readable=False)
    # Nothing else may write to the answers' pipe.
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    serve(requests, answers)


if __name__ == '__main__':
    main()

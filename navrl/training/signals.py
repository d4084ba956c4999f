"""Stopping a run on request: SIGTERM (a scheduler's preemption, ``docker stop``) and SIGINT
(Ctrl-C) end training after the current iteration, so its checkpoint holds every whole
iteration done; a second signal stops at once."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterable, Iterator
from typing import TypeVar

T = TypeVar("T")

STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class StopRequest:
    """A flag set by SIGTERM / SIGINT while :meth:`on_signals` is active."""

    def __init__(self) -> None:
        self.requested = False
        self.signal_name = ""

    def request(self, signum: int) -> None:
        """Records a stop request (the first signal); a second one raises KeyboardInterrupt."""
        if self.requested:
            raise KeyboardInterrupt(f"second {signal.Signals(signum).name}: stopping now")
        self.requested = True
        self.signal_name = signal.Signals(signum).name

    @contextlib.contextmanager
    def on_signals(self) -> Iterator[StopRequest]:
        """Installs the handlers for the block and restores the previous ones after it (a no-op
        outside the main thread, where Python cannot install handlers)."""
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        previous = {s: signal.getsignal(s) for s in STOP_SIGNALS}
        for s in STOP_SIGNALS:
            signal.signal(s, lambda signum, frame: self.request(signum))
        try:
            yield self
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)

    def until_requested(self, iterable: Iterable[T]) -> Iterator[T]:
        """Yields from ``iterable``; once a stop is requested, an error from it (collector workers
        that got the terminal's Ctrl-C too) ends the iteration instead of the run."""
        items = iter(iterable)
        while True:
            try:
                item = next(items)
            except StopIteration:
                return
            except Exception:
                if self.requested:
                    return
                raise
            yield item

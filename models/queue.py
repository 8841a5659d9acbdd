"""A queue of trials that may grow while a backend works through it (the streaming sweep)."""

from __future__ import annotations

import collections
from collections.abc import Iterable, Iterator


class TrialQueue:
    """(design, object, scenario) trials waiting for a backend.

    A backend reads it with ``take()`` as it has room (the engine driver: as
    batch slots free up) or by iterating it, which takes every trial queued
    by then. A consumer that puts more trials while handling a yielded group
    of results has them read by the same run if the backend reads lazily, or
    by the next run otherwise; the sweep reruns the backend until the queue
    stays empty.
    """

    def __init__(self, specs: Iterable = ()):
        self._items = collections.deque(specs)

    def put(self, spec) -> None:
        self._items.append(spec)

    def take(self):
        """The next trial, or None if none is waiting."""
        return self._items.popleft() if self._items else None

    def __len__(self) -> int:
        return len(self._items)

    def __iter__(self) -> Iterator:
        while self._items:
            yield self._items.popleft()

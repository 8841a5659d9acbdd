"""A queue of trials that may grow while a backend works through it (the streaming sweep)."""

from __future__ import annotations

import collections
from collections.abc import Iterable, Iterator


class Ticket:
    """A queued trial's place in its :class:`TrialQueue`: waiting until the backend takes it or it is withdrawn."""

    __slots__ = ("spec", "waiting")

    def __init__(self, spec):
        self.spec = spec
        self.waiting = True


class TrialQueue:
    """(design, object, scenario) trials waiting for a backend.

    A backend reads it with ``take()`` as it has room (the engine driver: as
    batch slots free up) or by iterating it, which takes every trial queued
    by then. A consumer that puts more trials while handling a yielded group
    of results has them read by the same run if the backend reads lazily, or
    by the next run otherwise; the sweep reruns the backend until the queue
    stays empty. A trial that is still waiting can be withdrawn with the
    ticket ``put`` returned: the backend never reads it.
    """

    def __init__(self, specs: Iterable = ()):
        self._items: collections.deque[Ticket] = collections.deque(Ticket(s) for s in specs)
        self._waiting = len(self._items)

    def put(self, spec) -> Ticket:
        ticket = Ticket(spec)
        self._items.append(ticket)
        self._waiting += 1
        return ticket

    def take(self):
        """The next waiting trial, or None if none is waiting."""
        while self._items:
            ticket = self._items.popleft()
            if ticket.waiting:
                ticket.waiting = False
                self._waiting -= 1
                return ticket.spec
        return None

    def withdraw(self, ticket: Ticket) -> bool:
        """Take the ticket's trial out of the queue if it is still waiting; whether it was."""
        if not ticket.waiting:
            return False
        ticket.waiting = False
        self._waiting -= 1
        return True

    def __len__(self) -> int:
        """Trials waiting (neither taken nor withdrawn)."""
        return self._waiting

    def __iter__(self) -> Iterator:
        while (spec := self.take()) is not None:
            yield spec

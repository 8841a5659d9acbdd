"""A worker-process map that survives hanging items: each chunk's result in order, a hung item as a marker."""

from __future__ import annotations

import collections
import multiprocessing as mp
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from .workers import init_worker


@dataclass(frozen=True)
class Unfinished:
    """An item the pool gave up on: counted as an error by the sweep and never stored, so a rerun retries it.

    item: what was submitted (a sweep passes its trial spec).
    message: why it did not finish.
    """

    item: object
    message: str


def guarded_map(fn: Callable[[list], list], chunks: list[list], workers: int, timeout_s: float,
                on_timeout: Callable[[object], Unfinished], item_timeout_s: float = 5.0,
                skip: Callable[[object], bool] = lambda item: False, ahead: int = 4) -> Iterator[list]:
    """fn over chunks on worker processes, yielding each chunk's result in order as it is collected.

    At most ``ahead`` chunks per worker are submitted beyond the one being
    collected, so results never pile up in memory faster than the consumer
    takes them. A chunk not done within timeout_s of being waited for
    (item_timeout_s for a single item) has its pool terminated: the chunks
    already done are kept, the other submitted ones retried item by item, the
    unsubmitted ones as they are; an item that times out alone, or for which
    ``skip(item)`` is then true, yields ``[on_timeout(item)]`` instead. One
    hanging item therefore cannot stall a sweep. Workers ignore Ctrl-C and die with
    this process (:mod:`.workers`): an interrupted or killed sweep leaves none behind.
    """
    queue = collections.deque(c for c in chunks if c)
    while queue:
        retry: list[list] = []
        with mp.get_context("fork").Pool(workers, init_worker, (os.getpid(),)) as pool:
            inflight: collections.deque = collections.deque()
            while queue or inflight:
                while queue and len(inflight) < ahead * workers:
                    c = queue.popleft()
                    inflight.append((c, pool.apply_async(fn, (c,))))
                chunk, h = inflight.popleft()
                try:
                    result = h.get(timeout=timeout_s if len(chunk) > 1 else item_timeout_s)
                except mp.TimeoutError:
                    if len(chunk) == 1:
                        yield [on_timeout(chunk[0])]
                    else:
                        retry += [[item] for item in chunk]
                    for c, other in inflight:
                        if other.ready():
                            yield other.get()
                        else:
                            retry += [[item] for item in c]
                    pool.terminate()
                    break
                del h  # the collected result lives on only in the consumer
                yield result
        rest, queue = retry + list(queue), collections.deque()
        for c in rest:
            if len(c) == 1 and skip(c[0]):
                yield [on_timeout(c[0])]
            else:
                queue.append(c)

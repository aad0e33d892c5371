"""The input-stream status' memory: each anomaly of the input held for ``event_hold_s``, then released.

    hold = EventHold(pipeline, hold=5.0)          # times in the caller's clock (s, or ns with hold in ns)
    new = hold.take_new(pipeline, now)            # the pipeline's events since the last call, now held
    hold.add(now, {"kind": "malformed", ...})     # an event of the caller's own (an undecodable message)
    hold.held(now)                                # the events added within ``hold`` before ``now``, oldest first
    loud(new)                                     # any of them makes the input-stream status WARN

The node (wall clock, :func:`time.monotonic`) and the offline replay of a recording (the
messages' log times in ns) hold and release events by this one class, so the statuses they
publish list the same events. An event is held while ``now - added <= hold``; at most ``maxlen``
(256) are held, the oldest dropped first. :data:`QUIET_EVENTS` do not make the status WARN: a
monitor started mid-stream discards its first, incomplete window, which is expected.
"""
from __future__ import annotations

from collections import deque
from typing import Iterable, Mapping

__all__ = ["EventHold", "QUIET_EVENTS", "event_dict", "is_quiet_event", "loud", "MAX_HELD"]

#: event kinds that do not make the input-stream status WARN (reported at the OK level)
QUIET_EVENTS = ("incomplete",)
#: events held at most (the oldest dropped first)
MAX_HELD = 256


def event_dict(e) -> dict:
    """A :class:`~hht_monitor_node.pipeline.PipelineEvent` (or its dict) as a dict."""
    return dict(e) if isinstance(e, Mapping) else e.as_dict()


def is_quiet_event(e) -> bool:
    """True for an event that does not make the input-stream status WARN (:data:`QUIET_EVENTS`)."""
    e = event_dict(e)
    return e.get("kind") == "window_discarded" and any(f": {q}" in str(e.get("detail", "")) for q in QUIET_EVENTS)


def loud(events: Iterable) -> bool:
    """True if any of ``events`` makes the input-stream status WARN."""
    return any(not is_quiet_event(e) for e in events)


class EventHold:
    """Events with the time they were added, released ``hold`` later (the unit of the caller's clock).

    ``pipeline``: the :class:`~hht_monitor_node.pipeline.MonitorPipeline` whose events
    :meth:`take_new` collects; those it has already counted are not taken.
    """

    def __init__(self, pipeline, hold: float, maxlen: int = MAX_HELD):
        self.hold = hold
        self._held: deque = deque(maxlen=int(maxlen))
        self._seen = _total(pipeline)

    def add(self, now, event: Mapping) -> None:
        """Hold ``event`` (a dict) from ``now``."""
        self._held.append((now, event))

    def take_new(self, pipeline, now) -> list[dict]:
        """The pipeline's events since the previous call (all of them if more arrived than it keeps),
        as dicts, each held from ``now``."""
        total = _total(pipeline)
        new, self._seen = total - self._seen, total
        if new <= 0:
            return []
        evs = list(pipeline.events)
        out = [e.as_dict() for e in (evs[-new:] if new <= len(evs) else evs)]
        for d in out:
            self.add(now, d)
        return out

    def held(self, now) -> list[dict]:
        """The events held at ``now`` (added at ``now - hold`` or later), oldest first; older ones released."""
        horizon = now - self.hold
        while self._held and self._held[0][0] < horizon:
            self._held.popleft()
        return [e for _, e in self._held]


def _total(pipeline) -> int:
    return int(sum(pipeline.event_counts.values()))

"""One process that plays many recorded vibration streams live, each in its own namespace, at 1x.

    python -m rotor_hht.fleet_player SPEC.json

``SPEC.json``: ``{"streams": [{"namespace": "/r1", "bag": "bags/paper_crack.mcap", "delay_s": 0.0}, ...],
"samples": 17280, "log": "OUT.json", "wait_s": 60}``. Each stream publishes the ``rotor/vibration``
chunks of its bag on ``<namespace>/rotor/vibration`` as ``rotor_sim_node`` would: the same message
type (``std_msgs/Float64MultiArray``, the rotor_hht wire format), the simulator's publisher QoS
(:data:`msgs_util.topics.CHUNK_QOS`) and a ``stamp`` from this node's clock at the chunk's first
sample; one chunk when its last sample is due at 1x, the stream starting ``delay_s`` after the
common start (so that the streams' windows do not end together). A bag shorter than ``samples``
is played again and again, its sample indices, times and shaft angle continued (the bags are whole
windows of whole revolutions), so the monitor sees one stream without a gap.

The player waits (at most ``wait_s``) until every stream has a subscriber, prints
``PLAYING <wall ns of the start>`` on stdout, plays, and writes ``log``: per namespace the last
sample index and the wall time (``time.time_ns``) of the publication of every chunk, which is
what ``rotor-hht bench-fleet`` measures latency from. Inside a private network namespace only
(:mod:`rotor_hht.netns`).
"""
from __future__ import annotations

import heapq
import json
import sys
import time

import rclpy
import rclpy.qos
from rclpy.duration import Duration
from std_msgs.msg import Float64MultiArray

from msgs_util.cdr import chunk_to_cdr
from msgs_util.chunk import Chunk, format_stamp
from msgs_util.mcap_read import read_chunks
from msgs_util.topics import CHUNK_QOS, VIBRATION_TOPIC, resolve

__all__ = ["BagLoop", "play", "main"]

_PLACEHOLDER_NS = 1_000_000_000 * 10**9          # a stamp of the present's length (10 digits of seconds)
_PLACEHOLDER = format_stamp(_PLACEHOLDER_NS).encode("ascii")


class BagLoop:
    """The vibration chunks of a bag, played again and again with continued index, time and angle."""

    def __init__(self, path: str):
        self.chunks = read_chunks(path)
        if not self.chunks:
            raise ValueError(f"{path}: no {VIBRATION_TOPIC} chunks to play")
        first, last = self.chunks[0], self.chunks[-1]
        self.n_samples = last.first_index + last.n - first.first_index
        self.fs = first.fs
        self.angle_col = first.channels.index("shaft_angle") if "shaft_angle" in first.channels else None
        if self.angle_col is not None:
            a0, a1 = first.data[0, self.angle_col], last.data[-1, self.angle_col]
            self.angle_step = (a1 - a0) * self.n_samples / (self.n_samples - 1)     # one loop's angle
        self.ends = [c.first_index + c.n - first.first_index for c in self.chunks]   # samples after chunk j
        self._cdr: dict[int, tuple[bytes, int]] = {}

    def chunk(self, j: int, stamp_ns: int) -> Chunk:
        """Chunk ``j`` of the endless stream (``j >= len(chunks)``: a later loop), stamped ``stamp_ns``."""
        loop, k = divmod(j, len(self.chunks))
        c = self.chunks[k]
        data = c.data
        if loop and self.angle_col is not None:
            data = data.copy()
            data[:, self.angle_col] += loop * self.angle_step
        return Chunk(c.channels, c.units, c.fs, c.first_index + loop * self.n_samples,
                     c.t0 + loop * self.n_samples / c.fs, data, {**c.meta, "stamp": format_stamp(stamp_ns)})

    def cdr(self, j: int, stamp_ns: int) -> bytes:
        """``chunk_to_cdr(self.chunk(j, stamp_ns))``, the serialization of chunk ``j`` kept for the other
        streams of this bag (they play the same chunk within a window's time): only the stamp's digits
        differ, written into a copy (a stamp of another length is serialized anew)."""
        hit = self._cdr.get(j)
        if hit is None:
            body = chunk_to_cdr(self.chunk(j, _PLACEHOLDER_NS))
            hit = self._cdr[j] = (body, body.rindex(_PLACEHOLDER))
            for old in [i for i in self._cdr if i < j - 64]:
                del self._cdr[old]
        body, at = hit
        stamp = format_stamp(stamp_ns).encode("ascii")
        if len(stamp) != len(_PLACEHOLDER):
            return chunk_to_cdr(self.chunk(j, stamp_ns))
        return b"".join((body[:at], stamp, body[at + len(stamp):]))

    def start_s(self, j: int) -> float:
        """Stream time of chunk ``j``'s first sample from the stream's start [s]."""
        loop, k = divmod(j, len(self.chunks))
        return (loop * self.n_samples + (self.ends[k - 1] if k else 0)) / self.fs

    def last_index(self, j: int) -> int:
        """Sample index of chunk ``j``'s last sample."""
        loop, k = divmod(j, len(self.chunks))
        return self.chunks[0].first_index + loop * self.n_samples + self.ends[k] - 1

    def n_chunks(self, samples: int) -> int:
        """Chunks that hold the first ``samples`` samples (whole chunks)."""
        loop, rest = divmod(samples, self.n_samples)
        return loop * len(self.chunks) + sum(1 for e in [0, *self.ends[:-1]] if e < rest)


def play(node, spec: dict, out=sys.stdout) -> dict:
    """Play ``spec`` (module docstring); returns the log."""
    loops: dict[str, BagLoop] = {}
    streams = spec["streams"]
    qos = CHUNK_QOS.to_rclpy(rclpy.qos)
    pubs, players = [], []
    for s in streams:
        loop = loops.get(s["bag"]) or loops.setdefault(s["bag"], BagLoop(s["bag"]))
        pubs.append(node.create_publisher(Float64MultiArray, resolve(VIBRATION_TOPIC, s["namespace"]), qos))
        players.append(loop)
    deadline = time.monotonic() + float(spec.get("wait_s", 60.0))
    while any(p.get_subscription_count() < 1 for p in pubs) and time.monotonic() < deadline:
        time.sleep(0.05)
    samples = int(spec["samples"])
    todo = [pl.n_chunks(samples) for pl in players]
    log = {s["namespace"]: {"last_index": [], "published_ns": []} for s in streams}
    t0 = time.monotonic() + 0.2
    ros0 = node.get_clock().now().nanoseconds + 200_000_000
    print(f"PLAYING {time.time_ns() + 200_000_000}", file=out, flush=True)
    # (due monotonic time of the publication, stream, chunk): a chunk is published when its last sample is due
    heap = [(t0 + float(s.get("delay_s", 0.0)) + pl.start_s(1), i, 0) for i, (s, pl) in enumerate(zip(streams, players))]
    heapq.heapify(heap)
    while heap:
        due, i, j = heapq.heappop(heap)
        delay = due - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        pl = players[i]
        first_s = float(streams[i].get("delay_s", 0.0)) + pl.start_s(j)
        pubs[i].publish(pl.cdr(j, ros0 + int(round(first_s * 1e9))))
        entry = log[streams[i]["namespace"]]
        entry["published_ns"].append(time.time_ns())
        entry["last_index"].append(pl.last_index(j))
        if j + 1 < todo[i]:
            heapq.heappush(heap, (t0 + float(streams[i].get("delay_s", 0.0)) + pl.start_s(j + 2), i, j + 1))
    for p in pubs:
        p.wait_for_all_acked(Duration(seconds=2.0))
    return log


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if len(argv) != 1:
        print("usage: python -m rotor_hht.fleet_player SPEC.json", file=sys.stderr)
        return 2
    with open(argv[0], encoding="utf-8") as fh:
        spec = json.load(fh)
    rclpy.init(args=["fleet_player"])
    node = rclpy.create_node("rotor_hht_fleet_player")
    try:
        log = play(node, spec)
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    with open(spec["log"], "w", encoding="utf-8") as fh:
        json.dump(log, fh)
    print(f"rotor_hht fleet_player: {sum(len(v['last_index']) for v in log.values())} chunks on {len(log)} streams",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

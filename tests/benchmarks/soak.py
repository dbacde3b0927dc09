"""Soak benchmark of live sessions: ``python -m tests.benchmarks.soak``.

Starts the real server (``semantic-maps serve`` in a subprocess, ``served_tour``), creates
``--sessions`` live sessions from stata_floor1's header and streams its sensor messages to
all of them at once, each numbered (``seq``) with at most ``--window`` unacked, with a typed
utterance every ``--utterance-every`` messages; ``--subscribers`` event sockets listen to each
session. Prints the input throughput (acked messages/s), the ack latency (send to ``ack``)
p50/p95/p99, the dropped messages (inputs neither acked nor refused, and gaps in the event
``seq`` a subscriber saw: both must be 0) and the server's RSS over time (VmRSS).

Numbers only, not a test (DESIGN.md, 12).
"""

from __future__ import annotations

import argparse
import asyncio
import gzip
import json
import os
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from core.tours.samples import sample_tours_dir
from tests.benchmarks.latency_bench import utterance_texts
from tests.benchmarks.served_tour import ServedTour, serve_tour


def tour_prefix(tour: str, count: int) -> tuple[dict, list[dict]]:
    """The header and the first ``count`` sensor messages (no ground truth) of ``tour``."""
    with gzip.open(sample_tours_dir() / f"{tour}.jsonl.gz", "rt") as file:
        header, messages = json.loads(next(file)), []
        for line in file:
            message = json.loads(line)
            if message["type"] in ("odometry", "scan", "utterance"):
                messages.append(message)
                if len(messages) == count:
                    break
    return header, messages


def create_live(api: str, header: dict, particles: int) -> str:
    body = json.dumps({"header": header, "particles": particles}).encode()
    request = urllib.request.Request(
        f"{api}/api/sessions", data=body, headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(request, timeout=60) as response:
        return json.load(response)["id"]


def child_pid() -> int:
    """The pid of the ``serve`` subprocess: this process's child running ``app.cli.main``."""
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            command = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if ppid == os.getpid() and b"app.cli.main" in command:
            return int(entry.name)
    raise RuntimeError("no serve subprocess found")


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"no VmRSS for {pid}")


@dataclass
class Tally:
    sent: int = 0
    acked: int = 0
    duplicates: int = 0
    refused: list[str] = field(default_factory=list)
    ack_ms: list[float] = field(default_factory=list)
    seen: set[int] = field(default_factory=set)  # event seq numbers a subscriber got


async def subscribe(url: str, tally: Tally, stop: asyncio.Event) -> None:
    """Record the ``seq`` of every broadcast event a subscriber gets (its greeting, sent to
    it alone, has none)."""
    import websockets

    async with websockets.connect(url, max_size=None) as socket:
        while not stop.is_set():
            try:
                raw = await asyncio.wait_for(socket.recv(), 0.5)
            except TimeoutError:
                continue
            seq = json.loads(raw)["seq"]
            if seq is not None:
                tally.seen.add(seq)


async def stream(
    url: str, messages: list[dict], args: argparse.Namespace, tally: Tally, deadline: float
) -> None:
    """Send numbered input (a window of unacked at most) until the prefix or time runs out."""
    import websockets

    texts = utterance_texts(100)
    sent_at: dict[int, float] = {}
    window = asyncio.Semaphore(args.window)
    async with websockets.connect(url, max_size=None) as socket:

        async def receive() -> None:
            async for raw in socket:
                event = json.loads(raw)
                seq = event.get("input_seq")
                if seq not in sent_at:
                    continue
                if event["type"] == "ack":
                    tally.acked += 1
                    tally.duplicates += bool(event["duplicate"])
                    tally.ack_ms.append((time.perf_counter() - sent_at.pop(seq)) * 1e3)
                else:
                    tally.refused.append(f"{seq}: {event.get('reason')}")
                    sent_at.pop(seq)
                window.release()

        receiver = asyncio.create_task(receive())
        for seq, message in enumerate(messages):
            if time.monotonic() > deadline:
                break
            if seq and seq % args.utterance_every == 0:
                message = {"type": "utterance", "text": texts[(seq // args.utterance_every) % 100]}
            await window.acquire()
            sent_at[seq] = time.perf_counter()
            await socket.send(json.dumps({**message, "seq": seq}))
            tally.sent += 1
        drain = time.monotonic() + 30
        while sent_at and time.monotonic() < drain:
            await asyncio.sleep(0.05)
        receiver.cancel()


async def soak(served: ServedTour, args: argparse.Namespace) -> None:
    header, messages = tour_prefix(args.tour, args.messages)
    pid = child_pid()
    ids = [create_live(served.api, header, args.particles) for _ in range(args.sessions)]
    ws = served.api.replace("http://", "ws://", 1)
    tallies = [Tally() for _ in ids]
    subscribers = [Tally() for _ in ids for _ in range(args.subscribers)]
    stop, rss = asyncio.Event(), [(0.0, rss_mb(pid))]
    listeners = [
        asyncio.create_task(subscribe(f"{ws}/ws/sessions/{sid}/events", tally, stop))
        for index, sid in enumerate(ids)
        for tally in subscribers[index * args.subscribers : (index + 1) * args.subscribers]
    ]
    await asyncio.sleep(1.0)  # subscribed before the first message
    start = time.monotonic()

    async def sample_rss() -> None:
        while not stop.is_set():
            await asyncio.sleep(args.rss_every)
            rss.append((time.monotonic() - start, rss_mb(pid)))

    sampler = asyncio.create_task(sample_rss())
    await asyncio.gather(
        *(
            stream(f"{ws}/ws/sessions/{sid}/input", messages, args, tally, start + args.duration)
            for sid, tally in zip(ids, tallies, strict=True)
        )
    )
    elapsed = time.monotonic() - start
    await asyncio.sleep(2.0)  # the last events reach the subscribers
    stop.set()
    await asyncio.gather(*listeners, sampler, return_exceptions=True)
    rss.append((time.monotonic() - start, rss_mb(pid)))
    report(args, tallies, subscribers, elapsed, rss)


def missed_events(subscriber: Tally) -> int:
    """Event numbers a subscriber never got between its first and last: a session's
    broadcast events are numbered without gaps (acks, refusals, greetings are not)."""
    if not subscriber.seen:
        return 0
    span = set(range(min(subscriber.seen), max(subscriber.seen) + 1))
    return len(span - subscriber.seen)


def report(
    args: argparse.Namespace,
    tallies: list[Tally],
    subscribers: list[Tally],
    elapsed: float,
    rss: list[tuple[float, float]],
) -> None:
    acked = sum(t.acked for t in tallies)
    latencies = np.array([ms for t in tallies for ms in t.ack_ms])
    lost = sum(t.sent - t.acked - len(t.refused) for t in tallies)
    print(
        f"{args.sessions} live sessions x {args.subscribers} subscribers, particles "
        f"{args.particles}, window {args.window}, utterance every {args.utterance_every}, "
        f"{elapsed:.1f} s"
    )
    print(f"input: sent {sum(t.sent for t in tallies)}, acked {acked} ({acked / elapsed:.1f}/s)")
    if latencies.size:
        p50, p95, p99 = np.percentile(latencies, [50, 95, 99])
        print(
            f"ack latency ms: p50 {p50:.1f}  p95 {p95:.1f}  p99 {p99:.1f}  "
            f"max {latencies.max():.1f}"
        )
    refused = [r for t in tallies for r in t.refused]
    print(
        f"refused: {len(refused)} {refused[:5]}; duplicates: {sum(t.duplicates for t in tallies)}"
    )
    events = sum(len(s.seen) for s in subscribers)
    missed = sum(missed_events(s) for s in subscribers)
    print(f"events: {events} received ({events / elapsed:.1f}/s over all subscribers)")
    print(f"dropped: inputs {lost}, events {missed}")
    print("server RSS MB: " + "  ".join(f"{t:.0f}s {mb:.0f}" for t, mb in rss))
    assert lost == 0 and missed == 0, f"dropped {lost} inputs and {missed} events"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sessions", type=int, default=4)
    parser.add_argument("--subscribers", type=int, default=3, help="event sockets per session")
    parser.add_argument("--duration", type=float, default=60.0, help="seconds of streaming")
    parser.add_argument("--tour", default="stata_floor1")
    parser.add_argument("--messages", type=int, default=5000, help="the tour prefix to stream")
    parser.add_argument("--particles", type=int, default=3)
    parser.add_argument("--window", type=int, default=16, help="unacked input at most")
    parser.add_argument("--utterance-every", type=int, default=50)
    parser.add_argument("--rss-every", type=float, default=10.0, help="seconds between samples")
    args = parser.parse_args()
    with serve_tour(args.tour, particles=args.particles) as served:
        served.control("pause")  # the server's own replay session stays idle
        asyncio.run(soak(served, args))


if __name__ == "__main__":
    main()

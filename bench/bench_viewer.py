"""What the viewer and a live Foxglove client cost the lockstep loop (issue 14).

Runs the node graph in lockstep, alternating (so machine load hits every case alike):
  no-viewer   bringup --no-viewer
  viewer      the viewer node (markers at 50 Hz of sim time), no Foxglove
  fox-idle    bringup --foxglove, no client connected
  fox-client  bringup --foxglove with a WebSocket client subscribed to every channel
and prints the real-time factor and the viewer's CPU (% of a core) of each run. No recorder
(--no-record): what is measured is the loop, and a loaded machine's recorder may lose
samples of a long run, which would fail it.

    .venv/bin/python bench/bench_viewer.py [--duration 10] [--repeats 2]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ("no-viewer", "viewer", "fox-idle", "fox-client")


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _client(port: int, stop: threading.Event, counts: dict) -> None:
    """Subscribe to every advertised channel and count the frames until ``stop``."""
    import websockets

    async def run() -> None:
        ws = None
        while ws is None and not stop.is_set():
            try:
                ws = await websockets.connect(f"ws://127.0.0.1:{port}",
                                              subprotocols=["foxglove.sdk.v1"], max_size=None)
            except OSError:
                await asyncio.sleep(0.1)
        if ws is None:
            return
        async with ws:
            while not stop.is_set():
                try:
                    msg = await asyncio.wait_for(ws.recv(), 0.5)
                except TimeoutError:
                    continue
                except websockets.exceptions.ConnectionClosed:  # the run ended
                    return
                if isinstance(msg, str):
                    op = json.loads(msg)
                    if op["op"] == "advertise":
                        subs = [{"id": c["id"], "channelId": c["id"]} for c in op["channels"]]
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                else:
                    counts["frames"] = counts.get("frames", 0) + 1

    asyncio.run(run())


def run_case(case: str, duration: float, tmp: Path) -> dict:
    """One bringup run of ``case``; its real-time factor, viewer CPU and client frames."""
    out = tmp / f"{case}-{time.monotonic_ns()}.json"
    cmd = [sys.executable, "-m", "spacebot_ros.bringup", "--duration", str(duration),
           "--no-record", "--json", str(out), "--quiet"]
    port = _port()
    if case == "no-viewer":
        cmd.append("--no-viewer")
    elif case.startswith("fox"):
        cmd += ["--foxglove", str(port)]
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "43"),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    stop, counts = threading.Event(), {}
    client = None
    if case == "fox-client":
        client = threading.Thread(target=_client, args=(port, stop, counts))
        client.start()
    subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    stop.set()
    if client is not None:
        client.join()
    res = json.loads(out.read_text())
    viewer = res["reports"].get("viewer", {})
    wall = res["wall_time_s"]
    return {"rtf": res["real_time_factor"], "frames": counts.get("frames", 0),
            "viewer_cpu": 100 * viewer.get("cpu_loop_s", 0.0) / wall if viewer else 0.0,
            "sent": viewer.get("foxglove", {}).get("sent", {})}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    results: dict[str, list[dict]] = {c: [] for c in CASES}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for case in CASES:
                results[case].append(run_case(case, args.duration, Path(tmp)))
    print(f"lockstep, {args.duration:g} s per run, {args.repeats} alternating repeats, "
          f"load {os.getloadavg()[0]:.1f}")
    for case, runs in results.items():
        rtf = [r["rtf"] for r in runs]
        cpu = [r["viewer_cpu"] for r in runs]
        extra = f", client got {runs[-1]['frames']} frames" if case == "fox-client" else ""
        print(f"  {case:10s} real-time factor {statistics.median(rtf):.3f} "
              f"(runs {', '.join(f'{x:.3f}' for x in rtf)}), viewer CPU "
              f"{statistics.median(cpu):.1f} % of a core{extra}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""A lab radar bridged to twin's R17 rig: the radar side of the TCP protocol.

`twin run SCENE --rig r17:PORT` connects here (the controller's port + 1 by default, or
`[devices] radar` in --r17-config) and sends, one line each, answered with OK or ERR:

    CONFIG <start_frequency_hz> <bandwidth_hz> <samples> <prf_hz>
    TRIGGERS <n>   then n lines <t_s>       (or FREERUN)
    START

then reads one binary frame per sweep, little-endian:

    b"SWP1", seq u32, t_s f64 (scan clock, 0 at the controller's RUN), n u32, flags u32,
    n x (re f32, im f32)

and an end frame (n = 0, flags = 1) after the last sweep. Replace `Radar.sweep` with a call
to your radar (armed on the trigger, or free-running and time-stamped on the scan clock);
as shipped it replays a run folder written by `twin run`, so the bridge can be tried
without a radar:

    python3 examples/radar_bridge.py --run-dir out/suitcase --port 7001
"""

import argparse
import json
import socket
import struct
import time

import numpy as np


class Radar:
    """The radar behind the bridge. This one replays a run folder's sweeps."""

    def __init__(self, run_dir):
        acq = json.load(open(f"{run_dir}/acquisition.json"))
        self.start_frequency_hz = acq["start_frequency_hz"]
        self.bandwidth_hz = acq["bandwidth_hz"]
        self.samples = acq["samples"]
        self.echoes = np.load(f"{run_dir}/echoes.npy").astype(np.complex64)

    def accepts(self, f0, bandwidth, samples):
        close = lambda a, b: abs(a - b) <= 1e-9 * max(abs(b), 1.0)
        return (close(f0, self.start_frequency_hz) and close(bandwidth, self.bandwidth_hz)
                and samples == self.samples)

    def sweep(self, k):
        """Sweep k (complex64 samples, one per frequency)."""
        return self.echoes[k % len(self.echoes)]


def frame(seq, t_s, samples, end=False):
    samples = np.ascontiguousarray(samples, dtype="<c8")
    head = b"SWP1" + struct.pack("<IdII", seq, t_s, len(samples), 1 if end else 0)
    return head + samples.tobytes()


def serve(conn, radar, time_scale):
    f = conn.makefile("rb")
    triggers, prf = None, None
    while True:
        words = f.readline().decode().split()
        if not words:
            return
        if words[0] == "CONFIG" and len(words) == 5:
            f0, b, n, prf = float(words[1]), float(words[2]), int(words[3]), float(words[4])
            ok = radar.accepts(f0, b, n)
            conn.sendall(b"OK\n" if ok else b"ERR this radar cannot sweep that band\n")
        elif words[0] == "TRIGGERS" and len(words) == 2:
            triggers = [float(f.readline()) for _ in range(int(words[1]))]
            conn.sendall(b"OK\n")
        elif words[0] == "FREERUN":
            triggers = None
            conn.sendall(b"OK\n")
        elif words[0] == "START":
            conn.sendall(b"OK\n")
            break
        else:
            conn.sendall(b"ERR unknown command\n")
    if triggers is None:  # free-running at the PRF, as long as there is data to replay
        triggers = [k / prf for k in range(len(radar.echoes))]
    t0 = time.monotonic()
    for k, t in enumerate(triggers):
        time.sleep(max(0.0, t / time_scale - (time.monotonic() - t0)))
        conn.sendall(frame(k, t, radar.sweep(k)))
    conn.sendall(frame(len(triggers), 0.0, np.zeros(0, np.complex64), end=True))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run-dir", required=True, help="run folder to replay (twin run's output)")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=7001)
    p.add_argument("--time-scale", type=float, default=1.0, help="the scan clock's speed-up")
    p.add_argument("--once", action="store_true", help="serve one client, then exit")
    a = p.parse_args()
    radar = Radar(a.run_dir)
    with socket.create_server((a.host, a.port)) as s:
        print(f"radar bridge on tcp://{a.host}:{s.getsockname()[1]}", flush=True)
        while True:
            conn, _ = s.accept()
            with conn:
                try:
                    serve(conn, radar, a.time_scale)
                except (BrokenPipeError, ConnectionResetError):
                    pass
            if a.once:
                return


if __name__ == "__main__":
    main()

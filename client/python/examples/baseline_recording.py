#!/usr/bin/env python3
"""Example: send every frame of a .dogrec recording to dogserve's Baseline and print, per frame,
the dynamic cells and the objects with speed and heading.

    PYTHONPATH=BUILD/tests/python/gen:client/python \\
        python3 client/python/examples/baseline_recording.py REC.dogrec --server 127.0.0.1:50051
"""

import argparse
import math

import numpy as np

from dogclient import recording
from dogclient.client import DogClient


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--server", default="127.0.0.1:50051")
    p.add_argument("--token", default="")
    a = p.parse_args()
    with DogClient(a.server, token=a.token) as client:
        for frame in recording.read(a.recording).frames:
            result = client.baseline(frame.grid)
            print(f"frame {frame.grid.frame_index}: {int((result.labels == 2).sum())} dynamic "
                  f"cells, {len(result.objects)} objects")
            for o in result.objects:
                print(f"  #{o.id}: {o.cell_count} cells, {o.speed_mps:.2f} m/s, heading "
                      f"{math.degrees(o.heading_velocity_rad):.0f} deg, score {o.score:.2f}")
            if result.dynamic_probability is not None:
                print(f"  max P(dynamic) {float(np.max(result.dynamic_probability)):.3f}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""dogctl's command line: --help for the tool and each subcommand, exit 2 with the flag named
on usage errors, exit 1 for a recording that does not exist.

  dogctl_usage_e2e.py --dogctl BIN
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import dog_e2e  # noqa: E402


def expect(cmd, code, needle, stream="stderr"):
    r = dog_e2e.run(cmd, check=False, timeout_s=30)
    text = getattr(r, stream)
    assert r.returncode == code, f"{cmd}: exit {r.returncode}, expected {code}\n{r.stderr}"
    assert needle in text, f"{cmd}: '{needle}' not in {stream}:\n{text}"


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--dogctl", required=True)
    d = p.parse_args().dogctl
    expect([d, "--help"], 0, "replay", "stdout")
    expect([d, "--help"], 0, "render", "stdout")
    expect([d, "replay", "--help"], 0, "--rate realtime|max", "stdout")
    expect([d, "replay", "--help"], 0, "(default: localhost:50051)", "stdout")
    expect([d, "render", "--help"], 0, "--labels none|truth|result", "stdout")
    expect([d], 2, "Usage: dogctl")
    expect([d, "frobnicate"], 2, "unknown command 'frobnicate'")
    expect([d, "replay", "x.dogrec"], 2, "--task: required")
    expect([d, "replay", "x.dogrec", "--task", "dance"], 2,
           "--task: expected one of baseline, segment, orient; got 'dance'")
    expect([d, "replay", "x.dogrec", "--task", "baseline", "--rate", "fast"], 2, "--rate")
    expect([d, "replay", "x.dogrec", "--task", "baseline", "--deadline-ms", "0"], 2,
           "--deadline-ms: expected a value in [1,")
    expect([d, "replay", "--task", "baseline"], 2, "missing argument FILE.dogrec")
    expect([d, "render", "x.dogrec", "--out", "y.png", "--scale", "99"], 2, "--scale")
    expect([d, "replay", "/nonexistent/x.dogrec", "--task", "baseline"], 1, "NOT_FOUND")
    print("dogctl_usage_e2e: OK")


if __name__ == "__main__":
    try:
        main()
    except AssertionError as e:
        print(f"FAIL: {e}", file=sys.stderr)
        sys.exit(1)

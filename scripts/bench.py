#!/usr/bin/env python3
"""Thin wrapper: `python scripts/bench.py [--quick] [--out bench.json]` is `mjilc bench [options]`."""

import sys

from mjilc.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))

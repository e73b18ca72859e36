#!/usr/bin/env python3
"""Thin wrapper: `python scripts/crosscheck.py [--timestep DT]` is `mjilc crosscheck`."""

import sys

from mjilc.cli import main

if __name__ == "__main__":
    sys.exit(main(["crosscheck", *sys.argv[1:]]))

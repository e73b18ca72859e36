#!/usr/bin/env python3
"""Thin wrapper: `python scripts/reproduce_paper.py [options]` is `mjilc paper [options]`."""

import sys

from mjilc.cli import main

if __name__ == "__main__":
    sys.exit(main(["paper", *sys.argv[1:]]))

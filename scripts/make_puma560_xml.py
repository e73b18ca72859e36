#!/usr/bin/env python3
"""Write assets/puma560.xml and assets/two_link.xml from the parameter tables in mjilc.model.robot.

`python scripts/make_puma560_xml.py [--check]`: --check writes nothing and exits 1 if a committed file
differs from the tables (tests/test_arm_models.py makes the same check)."""

import argparse
import sys
from pathlib import Path

from mjilc.plants.arm import mjcf_text
from mjilc.model.robot import ROBOTS, arm_params

ASSETS = Path(__file__).resolve().parents[1] / "assets"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare only; exit 1 on a difference")
    args = parser.parse_args(argv)
    stale = []
    for robot in ROBOTS:
        path = ASSETS / f"{robot}.xml"
        text = mjcf_text(arm_params(robot))
        if args.check:
            if not path.is_file() or path.read_text() != text:
                stale.append(path.name)
        else:
            path.write_text(text)
            print(f"wrote {path}")
    if stale:
        print(f"out of date: {', '.join(stale)}; run scripts/make_puma560_xml.py", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

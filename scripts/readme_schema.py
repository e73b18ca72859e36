#!/usr/bin/env python3
"""Regenerate the README's schema section (between <!-- schema:start --> and <!-- schema:end -->) from
mjilc.config.SCHEMA. tests/test_config.py fails while the README is out of date."""

import re
from pathlib import Path

from mjilc.config import schema_markdown

readme = Path(__file__).resolve().parents[1] / "README.md"
text = readme.read_text()
new = re.sub(r"(<!-- schema:start -->\n).*?(<!-- schema:end -->)", lambda m: m.group(1) + schema_markdown() + m.group(2),
             text, flags=re.S)
readme.write_text(new)
print("README schema section", "updated" if new != text else "already current")

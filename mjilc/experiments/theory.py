"""Linear theory for the coupled loop against the PUMA 560 (docs/arm-learning.md):

    python -m mjilc.experiments.theory [--duration 2.0] [--iterations 10] [--json out.json]

Former module, kept as the command and for its imports: the code is in `mjilc.experiments.analyze`
(`coupled_theory`, beside the single joint's `analyze`); `theory` and `main` are its former names.
"""

from __future__ import annotations

from .analyze import MIMONormOptimal
from .analyze import coupled_theory as theory
from .analyze import theory_main as main

__all__ = ["MIMONormOptimal", "main", "theory"]


if __name__ == "__main__":
    main()

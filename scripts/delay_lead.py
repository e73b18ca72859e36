"""The lead delta of conventional ILC under an actuator delay: eq. 4 on the pass band against simulation
(docs/disturbances.md, "The guard and eq. 4 under delay").

    python scripts/delay_lead.py            # prints the table's rows (about 3 min on one core)
"""

from __future__ import annotations

import numpy as np

from mjilc.learning.approach import Approach
from mjilc.learning.driver import learn
from mjilc.analysis.guard import frequency_criterion, guard_conventional
from mjilc.learning.ilc import ConventionalILC
from mjilc.analysis.lifted import delayed_loop_model
from mjilc.control.feedback import ControllerParams, JointParams
from mjilc.plants.analytic import AnalyticJoint
from mjilc.plants.disturbances import DelayedDrive
from mjilc.control.reference import paper


def main() -> None:
    T = 0.01
    ref, c, p = paper(T), ControllerParams(), JointParams()
    band = np.linspace(1e-3, 15.0, 2000)  # Q's pass band [rad/s]
    print("| d | delta | eq. 4 mean (edge) | guard | simulated mean of iterations 40-49 [rad] |")
    for d in (0, 1):
        model = delayed_loop_model(p, c, "reference", d)
        for delta in range(7):
            ilc = ConventionalILC(T=T, cutoff=15.0, order=2, gamma=0.5, delta=delta)
            _, one_minus, _ = frequency_criterion(ilc, model, band)
            guard = guard_conventional(ilc, model, ref.N)
            plant = DelayedDrive(AnalyticJoint(p), d) if d else AnalyticJoint(p)
            r = learn(Approach("conventional", delta=delta), plant=plant, reference=ref, iterations=50, seed=0)
            print(f"| {d} | {delta} | {one_minus.mean():.4f} ({one_minus[-1]:.4f}) | {guard.decision} | "
                  f"{np.mean(r.error_norms[40:]):.4f} |", flush=True)


if __name__ == "__main__":
    main()

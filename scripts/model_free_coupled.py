"""Why model-free ILC diverges on the two-link arm while each axis's guard says it converges (docs/constrained.md,
"Model-free ILC is not safe on every arm").

The per-axis guard judges each joint's own loop model at the start pose. This script sets the coupled arm's loop
beside it: MuJoCo's two-link arm in closed loop linearised along the reference (`mjilc.analysis.linearised`,
T_u of N n x N n, sample-major), and predicts both learners' error maps on it:

* gradient ILC, u += B T̂' e with T̂ the per-axis models (block diagonal): e_{k+1} = (I - T B T̂') e_k;
* model-free ILC, whose gradient is measured by the time-reversed experiment on the plant itself:
  u += B J T J e (J the flip of the samples, joints kept): e_{k+1} = (I - T B J T J) e_k.

J T J is T' only for a time-invariant loop whose Markov parameters are symmetric; along an arm's path it is not.
It then runs both learners for five trials on MuJoCo and prints the measured norms and their ratios.

    python scripts/model_free_coupled.py        # about 10 s on one core
"""

from __future__ import annotations

import numpy as np

from mjilc.analysis.lifted import lifted_matrix
from mjilc.analysis.linearised import linearise
from mjilc.experiments.runner import learners_for, make_plant
from mjilc.io.config import build
from mjilc.learning.driver import drive
from mjilc.learning.per_axis import per_axis_models


def experiment(kind: str, iterations: int):
    return build({"experiment": {"name": kind, "iterations": iterations},
                  "plant": {"robot": "two_link", "kind": "mujoco"}, "reference": {"duration": 1.0},
                  "outputs": {"rerun": False, "figures": False}, "approach": [{"name": kind, "kind": kind}]})


def sample_major(blocks: list[np.ndarray]) -> np.ndarray:
    """The block-diagonal (per joint) lifted matrix of per-axis (N x N) blocks, indexed sample-major."""
    N, n = blocks[0].shape[0], len(blocks)
    out = np.zeros((N * n, N * n))
    for a, b in enumerate(blocks):
        out[a::n, a::n] = b
    return out


def main() -> None:
    exp = experiment("model-free", 5)
    loop = linearise(make_plant(exp, "mujoco"), exp.reference, controller=exp.controller,
                     feedforward=exp.feedforward() if exp.feedforward else None)
    N, n, T = loop.N, loop.n, loop.tu
    models = per_axis_models(exp.model, exp.reference.r[0], exp.controller)
    T_hat = sample_major([lifted_matrix(m.A, m.B, m.C, N) for m in models])
    betas = [a.beta for a in learners_for(exp, "mujoco")[0].ilc.learners]
    B = np.kron(np.eye(N), np.diag(betas))
    flip = np.zeros((N * n, N * n))
    for i in range(N):
        flip[i * n:(i + 1) * n, (N - 1 - i) * n:(N - i) * n] = np.eye(n)
    I = np.eye(N * n)
    print(f"sigma_max of the coupled loop's T_u: {np.linalg.norm(T, 2):.3f}; of each axis model: "
          + ", ".join(f"{np.linalg.norm(lifted_matrix(m.A, m.B, m.C, N), 2):.3f}" for m in models))
    print(f"beta per axis (1/sigma_max^2 of its model): " + ", ".join(f"{b:.4f}" for b in betas))
    print(f"||J T J - T'|| / ||T||: {np.linalg.norm(flip @ T @ flip - T.T, 2) / np.linalg.norm(T, 2):.3f}")
    for kind, M in (("gradient", I - T @ B @ T_hat.T), ("model-free", I - T @ B @ flip @ T @ flip)):
        rho = float(np.max(np.abs(np.linalg.eigvals(M))))
        learners = learners_for(experiment(kind, 5), "mujoco")
        drive(learners, 5)
        norms = learners[0].norms
        ratios = ", ".join(f"{b / a:.2f}" for a, b in zip(norms, norms[1:]))
        print(f"{kind}: predicted spectral radius {rho:.3f}; measured ||e_k|| " + ", ".join(f"{x:.3f}" for x in norms)
              + f" (ratios {ratios})")


if __name__ == "__main__":
    main()

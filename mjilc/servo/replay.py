"""`mjilc replay`: free-run the servo model from a parameter file on logs, as BAM's `bam.mae` does (docs/servo.md
"Replay").

For each log (raw logs resampled to the processed grid first), the model starts at entry 0's position and speed
and follows the logged goal positions and torque states with the chosen integrator; mae = mean over the entries
of |q_sim[n] - position[n]| [rad]. Nothing is quantised. Outputs in `out`: `replay.json` and one figure per log,
`<log stem>.png` (measured against simulated).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..errors import ConfigError
from ..io.outputs import check_output_dir, prepare_output_dir, write_json
from .bam import LogBatch, mae, rollout
from .logs import ServoLog, load_logs
from .model import T_REF, Bench, ServoParams, at_temperature, read_params
from .plants import DEFAULT_TIMESTEP, MujocoServo, ReferenceServo, simulate_log

Integrator = Literal["bam", "mujoco", "reference"]
INTEGRATORS: tuple[str, ...] = ("bam", "mujoco", "reference")


def simulate(params: ServoParams, logs: Sequence[ServoLog], integrator: str = "bam", *,
             timestep: float = DEFAULT_TIMESTEP) -> list[np.ndarray]:
    """q_sim (N,) [rad] per log with `integrator` ("bam": the vectorised engine; "mujoco" at `timestep`;
    "reference": scipy)."""
    if integrator not in INTEGRATORS:
        raise ConfigError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    if integrator == "bam":
        q = rollout(params, LogBatch.of(logs))[0]
        return [q[i, : log.N] for i, log in enumerate(logs)]
    out = []
    for log in logs:
        # a model with a temperature-dependent R runs at the log's mean temperature (the plants hold one R)
        p = at_temperature(params, float(np.nanmean(log.temp)) if np.isfinite(log.temp).any() else T_REF)
        plant = (MujocoServo(p, Bench.of(log), timestep=timestep) if integrator == "mujoco"
                 else ReferenceServo(p, Bench.of(log)))
        out.append(simulate_log(plant, log))
    return out


def replay(params_file: str | os.PathLike, log_files: Sequence[str | os.PathLike], *, integrator: str = "bam",
           out: str | os.PathLike = "results/replay", force: bool = False, figures: bool = True) -> dict[str, Any]:
    """Replay `log_files` (in the order given) with the parameters of `params_file` (BAM JSON or our TOML);
    write `out/replay.json` and, if `figures`, one PNG per log. Every input is checked before anything runs
    (`ConfigError`, one line). Returns what replay.json holds."""
    if integrator not in INTEGRATORS:
        raise ConfigError(f"--integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    check_output_dir(out, force=force)
    params = read_params(params_file)
    logs = load_logs(log_files)
    stems = [Path(log.name).name.removesuffix(".gz").removesuffix(".json") for log in logs]
    if figures and len(set(stems)) != len(stems):
        dup = next(s for s in stems if stems.count(s) > 1)
        raise ConfigError(f"two logs are named {dup!r}: their figures would overwrite each other; give each once")
    q_sims = simulate(params, logs, integrator)
    maes = [float(np.mean(np.abs(q - log.position))) for q, log in zip(q_sims, logs)]
    result: dict[str, Any] = {
        "params": {"file": str(params_file), "model": params.model, "values": params.values()},
        "integrator": integrator,
        "logs": [{"file": log.name, "kp": int(log.kp) if float(log.kp).is_integer() else log.kp,
                  "trajectory": log.trajectory, "mae": m}
                 for log, m in zip(logs, maes)],
        "mean_mae": float(np.mean(maes)),
    }
    folder = prepare_output_dir(out, force=force)
    if figures:
        from .figures import replay_figure

        for log, q, m, stem in zip(logs, q_sims, maes, stems):
            replay_figure(log, q, folder / f"{stem}.png",
                          title=f"{log.name}: kp {log.kp:g}, {log.trajectory}; {params.model} on {integrator}, "
                                f"MAE {1e3 * m:.1f} mrad")
    # last: a replay.json on disk means every output of this replay is (an interrupted one leaves none)
    write_json(folder / "replay.json", result)
    return result


def format_replay(result: dict[str, Any]) -> str:
    """The printed table: one row per log (MAE in mrad) and the mean."""
    rows = result["logs"]
    w = max(len("log"), *(len(r["file"]) for r in rows))
    t = max(len("trajectory"), *(len(r["trajectory"]) for r in rows))
    head = (f"{result['params']['model']} ({result['params']['file']}) on the {result['integrator']} integrator: "
            "MAE of the position [mrad]")
    lines = [head, f"  {'log':<{w}}  {'kp':>5}  {'trajectory':<{t}}  {'MAE':>8}"]
    for r in rows:
        lines.append(f"  {r['file']:<{w}}  {r['kp']:>5g}  {r['trajectory']:<{t}}  {1e3 * r['mae']:8.2f}")
    lines.append(f"  {'mean of ' + str(len(rows)):<{w}}  {'':>5}  {'':<{t}}  {1e3 * result['mean_mae']:8.2f}")
    return "\n".join(lines)


__all__ = ["INTEGRATORS", "Integrator", "format_replay", "replay", "simulate"]

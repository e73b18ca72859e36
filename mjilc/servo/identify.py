"""`mjilc identify`: fit the servo model's parameters to logs by least squares (docs/servo.md "Identification").

The fit minimises the sum over the training logs' samples of (q_sim[n] - position[n])^2, q_sim the free run of
the `bam` engine (BAM 1.0.2's discretisation, `mjilc.servo.bam.rollout`) from each log's first entry, with
`scipy.optimize.least_squares` (method "trf", box bounds `BOUNDS`, xtol = ftol = gtol = 1e-8, x_scale = `SCALE`).
Converged means status >= 1 (a tolerance was met; 0 is the evaluation budget).

The Jacobian is by forward differences, one column per parameter, step h_i = 1e-6 * SCALE_i (the opposite sign
where the forward point would leave the box), all n perturbed parameter sets rolled out in ONE vectorised call
(`rollout` of n sets x L logs), the residual of the base point reused from the last evaluation.

Uncertainty, from the Jacobian J (m residuals x n parameters) at the solution:

    s^2 = sum r^2 / (m - n)            the residual variance
    cov = s^2 (J^T J)^-1               (a pseudo-inverse if J is rank-deficient)
    sigma_i = sqrt(cov_ii),  95 % interval  theta_i +- 1.96 sigma_i

This assumes independent residuals. A free-run's residuals are strongly autocorrelated (the error of one sample
carries into the next), so these intervals are optimistic: with the residuals' lag-1 autocorrelation rho (pooled
over the logs), an AR(1) error widens every sigma by about sqrt((1 + rho) / (1 - rho)) (the variance inflation of
a mean of AR(1) samples); `identify.json` states rho and that factor beside the intervals. A parameter at a bound
has no meaningful interval (`at_bound`).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from scipy.optimize import least_squares

from ..errors import ConfigError
from ..io.outputs import check_output_dir, prepare_output_dir, write_json, write_text
from ..io.progress import Progress
from .bam import LogBatch, mae, rollout
from .logs import ServoLog, data_dir, load_logs
from .model import ALL_MODELS, MODEL_PARAMETERS, UNITS, ServoParams, params_toml, read_params

# box bounds [lower, upper] per parameter (units in mjilc.servo.model.UNITS): wide around physical values of an
# XL330 on this bench (k_t ~ 0.4 N m/A, R ~ 4 ohm, armature ~ 2e-3 kg m^2 against m l^2 = 4.9e-3)
BOUNDS: dict[str, tuple[float, float]] = {
    "kt": (0.05, 2.0), "R": (0.5, 20.0), "armature": (0.0, 0.05), "q_offset": (-0.5, 0.5),
    "friction_base": (0.0, 1.0), "friction_viscous": (0.0, 1.0), "friction_stribeck": (0.0, 1.0),
    "dtheta_stribeck": (1e-3, 20.0), "alpha": (0.1, 5.0), "load_friction_base": (0.0, 2.0),
    "load_friction_stribeck": (0.0, 2.0), "load_friction_motor": (0.0, 2.0), "load_friction_external": (0.0, 2.0),
    "load_friction_motor_stribeck": (0.0, 2.0), "load_friction_external_stribeck": (0.0, 2.0),
    "load_friction_motor_quad": (0.0, 20.0), "load_friction_external_quad": (0.0, 20.0),
    "max_current": (0.2, 5.0), "r_temp": (-0.2, 0.2),
}
# typical magnitudes: least_squares' x_scale and the finite-difference steps' unit
SCALE: dict[str, float] = {
    "kt": 0.4, "R": 4.0, "armature": 2e-3, "q_offset": 0.05, "friction_base": 0.05, "friction_viscous": 0.01,
    "friction_stribeck": 0.05, "dtheta_stribeck": 0.2, "alpha": 1.0, "load_friction_base": 0.1,
    "load_friction_stribeck": 0.1, "load_friction_motor": 0.1, "load_friction_external": 0.1,
    "load_friction_motor_stribeck": 0.1, "load_friction_external_stribeck": 0.1, "load_friction_motor_quad": 0.5,
    "load_friction_external_quad": 0.5, "max_current": 1.0, "r_temp": 0.004,
}
COPPER_R_TEMP = 0.00393  # [1/K] copper's temperature coefficient of resistance near 20-40 deg C
FD_STEP = 1e-6  # forward-difference step in units of SCALE: ~sqrt(machine eps) * 7, above the rollout's rounding
TOL = 1e-8  # xtol = ftol = gtol
MAX_NFEV = 400  # evaluation budget per fit (measured: the fits here converge in 10-60)
Z95 = 1.959963984540054  # two-sided 95 % normal quantile


def initial_params(model: str) -> ServoParams:
    """The starting point of a fit: BAM's published XL330 file of that model (`bam-params/mN.json`); for ours,
    M3's file with r_temp at copper's 0.00393 /K."""
    if model not in ALL_MODELS:
        raise ConfigError(f"--model must be one of {', '.join(ALL_MODELS)}, got {model!r}")
    if model == "ours":
        m3 = read_params(data_dir() / "bam-params" / "m3.json").values()
        return ServoParams(model="ours", **{k: m3[k] for k in MODEL_PARAMETERS["ours"] if k in m3},
                           r_temp=COPPER_R_TEMP, source="initial(ours)")
    return read_params(data_dir() / "bam-params" / f"{model}.json")


@dataclass(frozen=True)
class Fit:
    """One least-squares fit: the parameters, their uncertainty, and how the optimiser ended.

    sigma: standard deviations from s^2 (J^T J)^-1 (module docstring), in the parameters' units; rho: the
    residuals' pooled lag-1 autocorrelation; inflation = sqrt((1 + rho)/(1 - rho)); at_bound: names at a bound."""

    params: ServoParams
    sigma: dict[str, float]
    covariance: np.ndarray
    status: int
    message: str
    nfev: int
    njev: int
    cost: float
    rms: float
    rho: float
    inflation: float
    at_bound: tuple[str, ...]
    fit_time: float
    training: tuple[str, ...]
    supply: str = "header"

    @property
    def converged(self) -> bool:
        return self.status >= 1

    def intervals(self) -> dict[str, tuple[float, float]]:
        """95 % intervals theta +- 1.96 sigma (independent-residual assumption; see `inflation`)."""
        v = self.params.values()
        return {k: (v[k] - Z95 * s, v[k] + Z95 * s) for k, s in self.sigma.items()}


def _lag1(res: np.ndarray, mask: np.ndarray) -> float:
    """Pooled lag-1 autocorrelation of the residuals (L, N) over each log's own samples."""
    num = den = 0.0
    for r, m in zip(res, mask):
        x = r[m] - r[m].mean()
        num += float(np.dot(x[1:], x[:-1]))
        den += float(np.dot(x, x))
    return num / den if den > 0 else 0.0


def fit(logs: Sequence[ServoLog] | LogBatch, model: str = "ours", *, x0: ServoParams | None = None,
        supply: str = "header", fixed: Sequence[str] = (), progress: Callable[[int, float], None] | None = None,
        max_nfev: int = MAX_NFEV) -> Fit:
    """Least-squares fit of `model` to `logs` (module docstring). x0: the starting point (default
    `initial_params(model)`); fixed: parameter names held at x0's values; supply: `rollout`'s supply option;
    progress(evaluations, rms): called after every evaluation with the count so far and its residuals' rms [rad]."""
    batch = logs if isinstance(logs, LogBatch) else LogBatch.of(logs)
    start = x0 if x0 is not None else initial_params(model)
    if start.model != model:
        raise ConfigError(f"x0 is of model {start.model}, the fit of {model}")
    values = start.values()
    unknown = [k for k in fixed if k not in values]
    if unknown:
        raise ConfigError(f"fixed parameter {unknown[0]!r} is not one of {model}'s: {', '.join(values)}")
    names = [k for k in values if k not in fixed]
    lo = np.array([BOUNDS[k][0] for k in names])
    hi = np.array([BOUNDS[k][1] for k in names])
    scale = np.array([SCALE[k] for k in names])
    theta0 = np.clip(np.array([values[k] for k in names]), lo, hi)
    mask = batch.mask
    t0 = time.perf_counter()
    cache: dict[str, Any] = {}

    def coef(thetas: np.ndarray) -> np.ndarray:
        return np.stack([ServoParams(model=model, **{**values, **dict(zip(names, map(float, th)))}).coefficients()
                         for th in thetas])

    def residuals(q: np.ndarray) -> np.ndarray:  # (P, L, N) -> (P, m)
        return (q - batch.position)[:, mask]

    def fun(theta: np.ndarray) -> np.ndarray:
        r = residuals(rollout(coef(theta[None, :]), batch, supply=supply))[0]
        cache["theta"], cache["r"] = theta.copy(), r
        cache["nfev"] = cache.get("nfev", 0) + 1
        if progress is not None:
            progress(cache["nfev"], math.sqrt(float(np.mean(r**2))))
        return r

    def jac(theta: np.ndarray) -> np.ndarray:
        base = cache["r"] if np.array_equal(cache.get("theta"), theta) else fun(theta)
        h = FD_STEP * scale
        h = np.where(theta + h > hi, -h, h)
        pert = np.repeat(theta[None, :], len(names), axis=0) + np.diag(h)
        r = residuals(rollout(coef(pert), batch, supply=supply))  # ONE call: n sets x L logs
        return ((r - base[None, :]) / h[:, None]).T

    sol = least_squares(fun, theta0, jac=jac, bounds=(lo, hi), x_scale=scale, xtol=TOL, ftol=TOL, gtol=TOL,
                        method="trf", max_nfev=max_nfev)
    fit_time = time.perf_counter() - t0
    theta = sol.x
    params = ServoParams(model=model, **{**values, **dict(zip(names, map(float, theta)))},
                         source=f"fit({model})")
    J = jac(theta)
    r = cache["r"] if np.array_equal(cache.get("theta"), theta) else fun(theta)
    m, n = J.shape
    s2 = float(r @ r) / max(m - n, 1)
    cov = s2 * np.linalg.pinv(J.T @ J)
    sigma = {k: float(math.sqrt(max(cov[i, i], 0.0))) for i, k in enumerate(names)}
    full = np.zeros((batch.L, batch.N))
    full[mask] = r
    rho = _lag1(full, mask)
    inflation = math.sqrt((1 + rho) / (1 - rho)) if rho < 1 else math.inf
    tol = 1e-6 * scale
    at_bound = tuple(k for i, k in enumerate(names) if theta[i] - lo[i] <= tol[i] or hi[i] - theta[i] <= tol[i])
    return Fit(params=params, sigma=sigma, covariance=cov, status=int(sol.status), message=str(sol.message),
               nfev=int(sol.nfev), njev=int(sol.njev or 0), cost=float(sol.cost), rms=math.sqrt(float(r @ r) / m),
               rho=rho, inflation=inflation, at_bound=at_bound, fit_time=fit_time, training=batch.names,
               supply=supply)


# ---- the command ---------------------------------------------------------------------------------------------

def split_logs(logs: Sequence[ServoLog], validate_kp: float | None) -> tuple[list[ServoLog], list[ServoLog]]:
    """(training, held out): the logs at kp == validate_kp are held out (none when validate_kp is None)."""
    if validate_kp is None:
        return list(logs), []
    held = [log for log in logs if log.kp == validate_kp]
    train = [log for log in logs if log.kp != validate_kp]
    if not held:
        kps = ", ".join(sorted({f"{log.kp:g}" for log in logs}))
        raise ConfigError(f"--validate-kp {validate_kp:g}: no log has that kp (they have {kps}); pick one of those "
                          "or pass --validate-kp none")
    if not train:
        raise ConfigError(f"--validate-kp {validate_kp:g}: every log has that kp, nothing is left to fit; give logs "
                          "at other kp or pass --validate-kp none")
    return train, held


def _rows(params: ServoParams, logs: Sequence[ServoLog], supply: str) -> tuple[list[dict[str, Any]], list]:
    if not logs:
        return [], []
    batch = LogBatch.of(logs)
    q = rollout(params, batch, supply=supply)
    maes = mae(q, batch)[0]
    rows = [{"file": log.name, "kp": int(log.kp) if float(log.kp).is_integer() else log.kp,
             "trajectory": log.trajectory, "mae": float(e)} for log, e in zip(logs, maes)]
    return rows, [q[0, i, : log.N] for i, log in enumerate(logs)]


def _mean(rows: Sequence[dict[str, Any]]) -> float | None:
    return float(np.mean([r["mae"] for r in rows])) if rows else None


def fit_summary(f: Fit, train: Sequence[ServoLog], held: Sequence[ServoLog]) -> dict[str, Any]:
    """What identify.json holds of one fit (parameters with sigma and 95 % intervals, MAE per log)."""
    tr, _ = _rows(f.params, train, f.supply)
    ho, _ = _rows(f.params, held, f.supply)
    iv = f.intervals()
    return {
        "model": f.params.model, "status": f.status, "converged": f.converged, "message": f.message,
        "nfev": f.nfev, "njev": f.njev, "fit_time_s": f.fit_time, "supply": f.supply,
        "parameters": {k: {"value": v, "unit": UNITS[k], "sigma": f.sigma.get(k),
                           "interval95": list(iv[k]) if k in iv else None, "at_bound": k in f.at_bound}
                       for k, v in f.params.values().items()},
        "residual": {"rms": f.rms, "lag1_autocorrelation": f.rho, "sigma_inflation_ar1": f.inflation,
                     "note": "sigma = sqrt(diag(s^2 (J^T J)^-1)) assumes independent residuals; the residuals are "
                             "autocorrelated, so the intervals are optimistic by about sigma_inflation_ar1"},
        "training": tr, "held_out": ho, "mean_mae_training": _mean(tr), "mean_mae_held_out": _mean(ho),
    }


def _load_average() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def identify(log_files: Sequence[str | os.PathLike], *, model: str = "ours", validate_kp: float | None = 800.0,
             loto: bool = False, out: str | os.PathLike = "results/identify", force: bool = False,
             figures: bool = True, recording: bool = True, progress: bool | None = None,
             stream: TextIO | None = None) -> dict[str, Any]:
    """The `mjilc identify` command (module docstring; outputs in docs/servo.md "Identification"). Every input
    is checked before anything runs (`ConfigError`, one line). progress: a `mjilc.io.progress.Progress` line per
    fit on `stream` (stderr): evaluations so far and their rms; None = only when it is a terminal. Returns what
    identify.json holds."""
    if model not in ALL_MODELS:
        raise ConfigError(f"--model must be one of {', '.join(ALL_MODELS)}, got {model!r}")
    if validate_kp is not None and not (math.isfinite(validate_kp) and validate_kp >= 0):
        raise ConfigError(f"--validate-kp must be a kp >= 0 or 'none', got {validate_kp!r}")
    check_output_dir(out, force=force)
    logs = load_logs(log_files)
    names = [log.name for log in logs]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise ConfigError(f"two logs are named {dup!r}: their figures would overwrite each other; give each once")
    train, held = split_logs(logs, validate_kp)
    trajectories = list(dict.fromkeys(log.trajectory for log in logs))
    if loto and len(trajectories) < 2:
        raise ConfigError(f"--loto needs logs of at least 2 trajectories, got only {trajectories[0]!r}")
    bar = Progress(enabled=progress, stream=stream, unit=" evaluations")

    def fit_shown(fit_logs: Sequence[ServoLog], what: str) -> Fit:
        def shown(evaluations: int, rms: float) -> None:  # a fit's total is unknown: a count, no bar
            bar.update(evaluations, None, f"{what}, rms {1e3 * rms:.2f} mrad")

        try:
            return fit(fit_logs, model, progress=shown)
        finally:
            bar.close()

    folder = prepare_output_dir(out, force=force)
    main = fit_shown(train, f"fit {model}")
    result: dict[str, Any] = {"logs": [str(p) for p in log_files], "validate_kp": validate_kp,
                              "load_average": _load_average(), **fit_summary(main, train, held)}
    if loto:
        result["loto"] = []
        for tr in trajectories:
            tr_logs = [log for log in logs if log.trajectory != tr]
            ho_logs = [log for log in logs if log.trajectory == tr]
            f = fit_shown(tr_logs, f"fit {model} without {tr} ({len(tr_logs)} logs)")
            result["loto"].append({"left_out": tr, **fit_summary(f, tr_logs, ho_logs)})
    fit_info = {"method": "scipy.optimize.least_squares (trf, bounds), bam engine", "model": model,
                "training": ", ".join(main.training), "validate_kp": "none" if validate_kp is None else validate_kp,
                "status": main.status, "mean_mae_training_rad": result["mean_mae_training"]}
    if result["mean_mae_held_out"] is not None:
        fit_info["mean_mae_held_out_rad"] = result["mean_mae_held_out"]
    if figures or recording:
        rows, q_sims = _rows(main.params, logs, main.supply)
        role = {log.name: ("held out" if log in held else "training") for log in logs}
        if figures:
            from .figures import replay_figure

            for log, q, row in zip(logs, q_sims, rows):
                stem = log.name.removesuffix(".gz").removesuffix(".json")
                replay_figure(log, q, folder / f"{stem}.png",
                              title=f"{log.name}: kp {log.kp:g}, {log.trajectory} ({role[log.name]}); identified "
                                    f"{model}, MAE {1e3 * row['mae']:.1f} mrad")
        if recording:
            write_identify_recording(folder / "identify.rrd", logs, q_sims, [role[log.name] for log in logs])
    # last: identified.toml and identify.json on disk mean every output of this fit is (an interrupted one leaves
    # neither, so a half-written folder is never taken for a finished identification)
    write_text(folder / "identified.toml", params_toml(main.params, fit=fit_info))
    write_json(folder / "identify.json", result)
    return result


def write_identify_recording(path: str | os.PathLike, logs: Sequence[ServoLog], q_sims: Sequence[np.ndarray],
                             roles: Sequence[str]) -> Path:
    """A Rerun recording (through mjilc.io.record's one .rrd writer): per log, the measured and simulated position
    and the goal [rad] on the `time` timeline, one time-series view per log."""
    import rerun as rr
    import rerun.blueprint as rrb

    from ..io.record import write_rrd

    stems = [log.name.removesuffix(".gz").removesuffix(".json") for log in logs]

    def content(rec: Any) -> None:
        for log, q, stem in zip(logs, q_sims, stems):
            t_ns = np.rint(np.asarray(log.t) * 1e9).astype("timedelta64[ns]")
            index = [rr.TimeColumn("time", duration=t_ns)]
            for name, values, color in (("measured", log.position, (31, 119, 180)), ("simulated", q, (214, 39, 40)),
                                        ("goal", log.goal, (140, 140, 140))):
                entity = f"servo/{stem}/{name}"
                rec.log(entity, rr.SeriesLines(names=name, colors=[color]), static=True)
                rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=np.asarray(values)))

    views = [rrb.TimeSeriesView(name=f"{log.name}: kp {log.kp:g}, {log.trajectory} ({role}) [rad]",
                                origin=f"servo/{stem}") for log, stem, role in zip(logs, stems, roles)]
    bp = rrb.Blueprint(rrb.Grid(*views), rrb.TimePanel(timeline="time", state="collapsed"),
                       rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"))
    return write_rrd(path, "mjilc-identify", None, bp, content)


def format_identify(result: dict[str, Any]) -> str:
    """The printed summary: parameters with sigma, then MAE per log (training, held out) and LOTO means."""
    lines = [f"identified {result['model']} ({'converged' if result['converged'] else 'NOT converged'}: status "
             f"{result['status']}, {result['nfev']} evaluations, {result['fit_time_s']:.1f} s)"]
    for k, p in result["parameters"].items():
        s = p["sigma"]
        lines.append(f"  {k:<32} {p['value']:+.6g} {p['unit']:<10}" + (f" sigma {s:.3g}" if s is not None else "")
                     + ("  (at a bound)" if p["at_bound"] else ""))
    lines.append(f"  residual lag-1 autocorrelation {result['residual']['lag1_autocorrelation']:.4f}: the sigmas are "
                 f"optimistic by about x{result['residual']['sigma_inflation_ar1']:.1f}")
    lines.append("  MAE [mrad]: log, kp, trajectory, role")
    for role, key in (("training", "training"), ("held out", "held_out")):
        for r in result[key]:
            lines.append(f"    {r['file']:<26} {r['kp']:>5g}  {r['trajectory']:<16} {role:<9} {1e3 * r['mae']:8.2f}")
    lines.append(f"  mean training {1e3 * result['mean_mae_training']:.2f} mrad"
                 + (f", held out {1e3 * result['mean_mae_held_out']:.2f} mrad"
                    if result["mean_mae_held_out"] is not None else ""))
    for lo in result.get("loto", []):
        lines.append(f"  leave out {lo['left_out']:<16}: held-out mean {1e3 * lo['mean_mae_held_out']:.2f} mrad, "
                     f"training {1e3 * lo['mean_mae_training']:.2f} mrad, {lo['fit_time_s']:.1f} s, status "
                     f"{lo['status']}")
    return "\n".join(lines)


__all__ = ["BOUNDS", "COPPER_R_TEMP", "FD_STEP", "Fit", "MAX_NFEV", "SCALE", "TOL", "fit", "fit_summary", "format_identify",
           "identify", "initial_params", "split_logs", "write_identify_recording"]

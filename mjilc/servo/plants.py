"""The servo as a plant (`mjilc.core.Plant` style, n_joints = 1) on three engines (docs/servo.md "The engines").

The input is the firmware's goal position [rad], held over each `step(goal, duration, torque_enable=...)`: the
servo's own P loop is the controller, so reference injection means changing the goal. State: (q [rad], v [rad/s]).

* `BamServo`: BAM 1.0.2's discretisation, one explicit step of length `duration` per call (`mjilc.servo.bam`
  holds the same step vectorised over parameter sets x logs; a test holds the two equal).
* `MujocoServo`: a MuJoCo hinge with gravity and the pendulum's mass, the motor as MuJoCo's `dcmotor` (control =
  the voltage V, torque k_t (V - k_t v) / R, the back-EMF MuJoCo's own); torque off disables the actuator (its
  group in `opt.disableactuator`: ctrl = 0 would still brake through the back-EMF). What MuJoCo lacks is applied
  before every substep: the firmware (V from the substep's q, v), the friction budget as the joint's
  `frictionloss` (the viscous part is the joint's `damping`).
* `ReferenceServo`: the same continuous-time model integrated independently with scipy (`solve_ivp`, DOP853,
  rtol 1e-10): sliding phases with the friction -sign(v) tau_f - f_v v, a terminal event at v = 0, and ideal
  stiction (v = 0 while |tau_m + tau_e| <= tau_f at v = 0). The firmware is continuous (evaluated at every
  instant), as MuJoCo's tends to when its substep shrinks.

`simulate_log(plant, log)` replays a log's goals and torque states from its first entry.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
from scipy.integrate import solve_ivp

from ..errors import ConfigError
from .logs import ServoLog
from .model import (ALPHA, ARMATURE, ERROR_GAIN, FB, FS, FV, GRAVITY, IMAX, KT, LE, LES, LM, LMS, MAX_DUTY,
                    QE, QM, Q_OFFSET, R_, VELOCITY_LIMIT, VS, Bench, ServoParams, firmware_duty, friction_budget,
                    gravity_torque, motor_torque)

DEFAULT_TIMESTEP = 2.5e-4  # [s] MuJoCo's substep: 20 per 5 ms sample (docs/servo.md, measured gap)
ACTUATOR_GROUP = 1  # the dcmotor's group, the bit of opt.disableactuator that turns the torque off
_POINT_INERTIA = 1e-9  # [kg m^2] MuJoCo needs a body inertia > 0; taken out of the armature (docs/servo.md)


def _sign(x: float) -> int:
    return int(x > 0) - int(x < 0)


class _Servo:
    """Shared state handling and checks."""

    n_joints = 1

    def __init__(self, params: ServoParams, bench: Bench) -> None:
        if not isinstance(params, ServoParams):
            raise ConfigError(f"params must be a ServoParams, got {type(params).__name__}")
        if not isinstance(bench, Bench):
            raise ConfigError(f"bench must be a Bench, got {type(bench).__name__}")
        self.params = params
        self.bench = bench
        self._coef = params.coefficients()  # the array, for the numpy functions of mjilc.servo.model
        self._c = [float(x) for x in self._coef]  # floats, for the per-substep arithmetic
        self._inertia = bench.inertia(params.armature)
        self._q = 0.0
        self._v = 0.0

    # the model's pieces on floats (the same formulas as mjilc.servo.model, which a test compares)
    def _motor(self, goal: float, q: float, v: float, enable: bool) -> tuple[float, float]:
        """(V [V], tau_m [N m]) from the firmware at (q, v)."""
        c, b = self._c, self.bench
        kt, R = c[KT], c[R_]
        duty = (goal - q) * b.kp * ERROR_GAIN
        center, span = kt * v / b.vin, R * c[IMAX] / b.vin
        duty = min(max(duty, center - span), center + span)
        duty = min(max(duty, -MAX_DUTY), MAX_DUTY)
        volts = b.vin * duty
        return volts, ((kt * volts / R - kt**2 * v / R) if enable else 0.0)

    def _gravity(self, q: float) -> float:
        return self.bench.mass * -GRAVITY * self.bench.length * math.sin(q + self._c[Q_OFFSET])

    def _budget(self, tau_m: float, tau_e: float, v: float) -> float:
        """The static friction budget tau_f [N m] (without f_v |v|)."""
        c = self._c
        s = math.exp(-(abs(v / c[VS]) ** c[ALPHA]))
        budget = c[FB] + abs(tau_e * c[LE] - tau_m * c[LM]) + s * c[FS] + abs(tau_e * c[LES] - tau_m * c[LMS]) * s
        if _sign(tau_e) != _sign(tau_m):
            ae, am = abs(tau_e), abs(tau_m)
            budget += s * ((c[QE] * ae**2 if ae < am else 0.0) + (c[QM] * am**2 if ae > am else 0.0))
        return budget

    def reset(self, q: Any = 0.0, qd: Any = 0.0) -> None:
        """Place the joint at q [rad] with velocity qd [rad/s]."""
        q, qd = float(np.asarray(q).reshape(-1)[0]), float(np.asarray(qd).reshape(-1)[0])
        if not (math.isfinite(q) and math.isfinite(qd)):
            raise ConfigError(f"reset needs a finite state, got q={q!r} rad, qd={qd!r} rad/s")
        self._q, self._v = q, qd

    def state(self) -> np.ndarray:
        """(q [rad], v [rad/s])."""
        return np.array([self._q, self._v])

    def set_state(self, s: Any) -> None:
        """Restore a `state()`."""
        s = np.asarray(s, dtype=float).reshape(-1)
        if s.shape != (2,):
            raise ConfigError(f"state must be (q, v), got shape {s.shape}")
        self.reset(s[0], s[1])

    @staticmethod
    def _check(goal: Any, duration: float) -> tuple[float, float]:
        goal = float(np.asarray(goal).reshape(-1)[0])
        if not math.isfinite(goal):
            raise ConfigError(f"goal must be finite, got {goal!r} rad")
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise ConfigError(f"duration must be finite and > 0, got {duration!r} s")
        return goal, float(duration)


class BamServo(_Servo):
    """BAM 1.0.2's discretisation as a plant: each `step` is one explicit step of length `duration`."""

    def step(self, goal: Any, duration: float, *, torque_enable: bool = True) -> tuple[float, float]:
        """Hold `goal` [rad] for one step of `duration` [s]; returns (q, v) after it."""
        goal, dt = self._check(goal, duration)
        c, b = self._coef, self.bench
        q, v = self._q, self._v
        volts = b.vin * firmware_duty(goal, q, v, b.kp, b.vin, c[KT], c[R_], c[IMAX])
        tau_m = motor_torque(volts, v, c[KT], c[R_], bool(torque_enable))
        tau_e = gravity_torque(q, c[Q_OFFSET], b.mass, b.length)
        budget = friction_budget(c, tau_m, tau_e, v) + c[FV] * abs(v)
        net = tau_m + tau_e
        stop = (self._inertia / dt) * v + net
        net = net - np.sign(stop) * min(abs(stop), budget)
        a = net / self._inertia
        v = float(np.clip(v + a * dt, -VELOCITY_LIMIT, VELOCITY_LIMIT))
        self._q, self._v = float(q + v * dt + 0.5 * a * dt**2), v
        return self._q, self._v


def servo_spec(params: ServoParams, bench: Bench, timestep: float) -> mujoco.MjSpec:
    """The MJCF of the bench: a hinge about y under gravity -z, the mass m as a point at distance l whose
    angle is q + q_offset from straight down (so MuJoCo's gravity torque is -m g l sin(q + q_offset)),
    armature I - m l^2, and the XL330 as a `dcmotor` (motorconst k_t, resistance R) in group 1."""
    off, l = params.q_offset, bench.length
    inertia_pt = _POINT_INERTIA
    armature = params.armature - inertia_pt  # the point's own inertia about y is part of I
    if armature < 0:
        raise ConfigError(f"{params.source}: armature {params.armature!r} kg m^2 is below MuJoCo's minimum body "
                          f"inertia {inertia_pt!r} kg m^2; use the bam or reference engine")
    xml = f"""<mujoco model="xl330_pendulum">
  <option timestep="{timestep!r}" gravity="0 0 {-GRAVITY!r}" integrator="implicitfast"><flag contact="disable"/></option>
  <worldbody>
    <body name="pendulum">
      <joint name="servo" type="hinge" axis="0 1 0" armature="{armature!r}" damping="{params.friction_viscous!r}"
             frictionloss="0" solreffriction="{2 * timestep!r} 1" solimpfriction="0.9999 0.9999 0.001 0.5 2"/>
      <inertial pos="{-l * math.sin(off)!r} 0 {-l * math.cos(off)!r}" mass="{bench.mass!r}"
                diaginertia="{inertia_pt!r} {inertia_pt!r} {inertia_pt!r}"/>
    </body>
  </worldbody>
  <actuator>
    <dcmotor name="xl330" joint="servo" motorconst="{params.kt!r} {params.kt!r}" resistance="{params.R!r}"
             group="{ACTUATOR_GROUP}"/>
  </actuator>
</mujoco>"""
    return mujoco.MjSpec.from_string(xml)


class MujocoServo(_Servo):
    """The servo on MuJoCo (module docstring); `timestep` [s] must divide every step's duration."""

    def __init__(self, params: ServoParams, bench: Bench, *, timestep: float = DEFAULT_TIMESTEP) -> None:
        super().__init__(params, bench)
        if not (isinstance(timestep, (int, float)) and math.isfinite(timestep) and timestep > 0):
            raise ConfigError(f"timestep must be finite and > 0, got {timestep!r} s")
        self.timestep = float(timestep)
        self.model = servo_spec(params, bench, self.timestep).compile()
        self.data = mujoco.MjData(self.model)

    def reset(self, q: Any = 0.0, qd: Any = 0.0) -> None:
        super().reset(q, qd)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[0], self.data.qvel[0] = self._q, self._v

    def state(self) -> np.ndarray:
        return np.array([self.data.qpos[0], self.data.qvel[0]])

    def substeps(self, duration: float) -> int:
        n = round(duration / self.timestep)
        if n < 1 or abs(n * self.timestep - duration) > 1e-9 * duration:
            raise ConfigError(f"timestep = {self.timestep!r} s does not divide the step duration = {duration!r} s; "
                              f"choose duration/n, e.g. {duration / max(1, n):.6g}")
        return n

    def step(self, goal: Any, duration: float, *, torque_enable: bool = True) -> tuple[float, float]:
        """Hold `goal` [rad] for `duration` [s] (firmware and friction budget renewed every substep)."""
        goal, duration = self._check(goal, duration)
        m, d = self.model, self.data
        enable = bool(torque_enable)
        m.opt.disableactuator = 0 if enable else 1 << ACTUATOR_GROUP
        for _ in range(self.substeps(duration)):
            q, v = float(d.qpos[0]), float(d.qvel[0])
            volts, tau_m = self._motor(goal, q, v, enable)
            d.ctrl[0] = volts if enable else 0.0
            m.dof_frictionloss[0] = self._budget(tau_m, self._gravity(q), v)
            mujoco.mj_step(m, d, 1)
        q, v = float(d.qpos[0]), float(d.qvel[0])
        if not (math.isfinite(q) and math.isfinite(v)):
            raise ConfigError(f"MuJoCo diverged (q={q!r}, v={v!r}); lower the timestep {self.timestep!r} s")
        self._q, self._v = q, v
        return q, v


class ReferenceServo(_Servo):
    """The continuous-time servo integrated with scipy (module docstring): rtol, atol of `solve_ivp`."""

    def __init__(self, params: ServoParams, bench: Bench, *, rtol: float = 1e-10, atol: float = 1e-12) -> None:
        super().__init__(params, bench)
        self.rtol, self.atol = float(rtol), float(atol)

    def _net(self, goal: float, q: float, v: float, enable: bool) -> tuple[float, float]:
        """(tau_m + tau_e, tau_f) at (q, v) [N m]."""
        _, tau_m = self._motor(goal, q, v, enable)
        tau_e = self._gravity(q)
        return tau_m + tau_e, self._budget(tau_m, tau_e, v)

    def step(self, goal: Any, duration: float, *, torque_enable: bool = True) -> tuple[float, float]:
        """Hold `goal` [rad] for `duration` [s]; returns (q, v) at its end."""
        goal, duration = self._check(goal, duration)
        enable = bool(torque_enable)
        fv, inertia = self._c[FV], self._inertia
        t, q, v = 0.0, self._q, self._v
        while t < duration:
            if v == 0.0:
                net, budget = self._net(goal, q, 0.0, enable)
                if abs(net) <= budget:  # stuck: nothing changes until the goal or the torque state does
                    break
                direction = 1.0 if net > 0 else -1.0
            else:
                direction = 1.0 if v > 0 else -1.0

            def rhs(_t: float, y: np.ndarray, d: float = direction) -> list[float]:
                qq, vv = float(y[0]), float(y[1])
                net, budget = self._net(goal, qq, vv, enable)
                return [vv, (net - d * budget - fv * vv) / inertia]

            def stopped(_t: float, y: np.ndarray) -> float:
                return y[1]

            stopped.terminal = True  # type: ignore[attr-defined]
            stopped.direction = -direction  # type: ignore[attr-defined]
            sol = solve_ivp(rhs, (t, duration), [q, v], method="DOP853", rtol=self.rtol, atol=self.atol,
                            events=stopped)
            if sol.status < 0:
                raise ConfigError(f"the reference integration failed: {sol.message}")
            if sol.status == 1:  # v reached 0: stick, or slide on the other way from rest
                t, q, v = float(sol.t_events[0][0]), float(sol.y_events[0][0][0]), 0.0
            else:
                t, q, v = duration, float(sol.y[0, -1]), float(sol.y[1, -1])
        self._q, self._v = q, v
        return q, v


def simulate_log(plant: Any, log: ServoLog) -> np.ndarray:
    """Replay `log` on `plant`: reset at entry 0's (position, speed), then one `step(goal[n], dt,
    torque_enable=...)` per sample; returns q_sim (N,) [rad], q_sim[n] recorded before step n."""
    if not log.processed:
        raise ConfigError(f"{log.file}: a raw log; resample it first (mjilc.servo.logs.resample)")
    plant.reset(log.position[0], log.speed[0])
    q = np.empty(log.N)
    for n in range(log.N):
        q[n] = plant.state()[0]
        plant.step(log.goal[n], log.dt, torque_enable=bool(log.torque_enable[n]))
    return q


ENGINES = {"bam": BamServo, "mujoco": MujocoServo, "reference": ReferenceServo}


def make_plant(engine: str, params: ServoParams, bench: Bench, **options: Any) -> _Servo:
    """The servo plant of `engine` ("bam", "mujoco" or "reference")."""
    if engine not in ENGINES:
        raise ConfigError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    return ENGINES[engine](params, bench, **options)


__all__ = ["ACTUATOR_GROUP", "BamServo", "DEFAULT_TIMESTEP", "ENGINES", "MujocoServo", "ReferenceServo",
           "make_plant", "servo_spec", "simulate_log"]

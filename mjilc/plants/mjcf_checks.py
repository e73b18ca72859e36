"""Is a user's MJCF the joint of eq. 28-29? Refuse, before anything is compiled, what would change the physics.

`MujocoJoint` writes J, f_c, f_v, the armature (0) and the friction solver settings into the model and
disables the motor's control and force limits, so those are *modelled*. Everything else that adds a torque
or a constraint on the hinge is *refused*, because the run would otherwise "complete" on a different plant
(a gear of 2 doubles the torque; a joint range adds a limit constraint; docs/faults.md):

  * exactly one joint (a hinge), exactly one actuator: a `motor` on that hinge with gear (1, 0, 0, 0, 0, 0),
    no activation dynamics, gain 1 and no bias, no actuator damping, armature or delay;
  * the hinge has no range (limit), no actuator-force limit, no stiffness (spring) and no spring-damper;
  * no tendons, equality constraints, flexes, plugins or explicit contact pairs;
  * contacts disabled, or no geom of the joint's body able to collide with another body's geom;
  * no fluid forces (option density and viscosity 0) and none of the flags that switch off the
    modelled friction or the motor (frictionloss, damper, constraint, actuation).
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from ..errors import ConfigError

__all__ = ["load_spec", "check_spec"]


def load_spec(path: str | Path) -> mujoco.MjSpec:
    """Parse the MJCF at `path`; a file that does not load raises `ConfigError` with MuJoCo's message on one line."""
    from ..model import limits  # before MuJoCo prints "XML contains a 'NaN'" and compiles it (docs/faults.md, Bounds)
    limits.check_mjcf_text(path)
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        text = "; ".join(line.strip() for line in str(exc).strip().splitlines() if line.strip())
        raise ConfigError(f"MJCF {str(path)!r} does not load: {text or type(exc).__name__}") from None


def _limited(flag, lo_hi) -> bool:
    """MuJoCo's limited="auto" means limited iff a nonzero range is given (compiler autolimits)."""
    if flag == mujoco.mjtLimited.mjLIMITED_TRUE:
        return True
    return flag == mujoco.mjtLimited.mjLIMITED_AUTO and bool(np.any(np.asarray(lo_hi) != 0))


def _problems(spec: mujoco.MjSpec) -> list[str]:
    out: list[str] = []
    joints = list(spec.joints)
    hinges = [j for j in joints if j.type == mujoco.mjtJoint.mjJNT_HINGE]
    if len(joints) != 1 or len(hinges) != 1:
        out.append(f"it has {len(joints)} joint(s), {len(hinges)} hinge(s); exactly one joint, a hinge, is modelled")
        return out
    joint = hinges[0]
    name = joint.name or "(unnamed)"
    acts = list(spec.actuators)
    if not acts:
        out.append(f"it needs a motor actuator on its hinge; add <motor joint=\"{name}\" gear=\"1\"/>")
    elif len(acts) != 1:
        out.append(f"it has {len(acts)} actuators; exactly one motor on the hinge is modelled")
    for a in acts:
        label = f"actuator {a.name or '(unnamed)'!r}"
        gear = np.asarray(a.gear, dtype=float)
        if gear[0] != 1.0 or np.any(gear[1:] != 0):
            out.append(f"{label} has gear {gear[0]:g}; the torque u of eq. 28 needs gear=\"1\"")
        if a.dyntype != mujoco.mjtDyn.mjDYN_NONE:
            out.append(f"{label} has activation dynamics ({a.dyntype.name}); use a plain <motor>")
        if a.gaintype != mujoco.mjtGain.mjGAIN_FIXED or a.gainprm[0] != 1.0 or a.biastype != mujoco.mjtBias.mjBIAS_NONE:
            out.append(f"{label} is not a motor (gain 1, no bias); use <motor joint=\"{name}\" gear=\"1\"/>")
        for attr in ("damping", "armature", "delay"):
            value = getattr(a, attr, 0.0)
            if np.any(np.asarray(value, dtype=float) != 0):
                out.append(f"{label} has {attr} {np.asarray(value).tolist()}; remove it")
    if _limited(joint.limited, joint.range):
        out.append(f"joint {name!r} has a range {np.asarray(joint.range).tolist()} (a joint limit); remove range/limited")
    if _limited(joint.actfrclimited, joint.actfrcrange):
        out.append(f"joint {name!r} limits the actuator force {np.asarray(joint.actfrcrange).tolist()}; remove actuatorfrcrange")
    if np.any(np.asarray(joint.stiffness) != 0):
        out.append(f"joint {name!r} has stiffness {np.asarray(joint.stiffness).tolist()} (a spring); remove it")
    if np.any(np.asarray(joint.springdamper) != 0):
        out.append(f"joint {name!r} has springdamper {np.asarray(joint.springdamper).tolist()}; remove it")
    for what in ("tendons", "equalities", "flexes", "plugins", "pairs"):
        items = list(getattr(spec, what, []))
        if items:
            out.append(f"it has {len(items)} {what}; none is part of eq. 28-29")
    opt = spec.option
    if opt.density != 0 or opt.viscosity != 0:
        out.append(f"option density/viscosity ({opt.density!r}, {opt.viscosity!r}) add fluid forces; set them to 0")
    off = {"frictionloss": mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS, "damper": mujoco.mjtDisableBit.mjDSBL_DAMPER,
           "constraint": mujoco.mjtDisableBit.mjDSBL_CONSTRAINT, "actuation": mujoco.mjtDisableBit.mjDSBL_ACTUATION}
    for flag, bit in off.items():
        if opt.disableflags & int(bit):
            out.append(f"<flag {flag}=\"disable\"/> switches off part of eq. 28; remove it")
    if not opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_CONTACT):
        arm = joint.parent
        own = list(arm.geoms)
        others = [g for b in spec.bodies if b != arm for g in b.geoms]
        for g in own:
            for h in others:
                if (g.contype & h.conaffinity) or (h.contype & g.conaffinity):
                    out.append("contacts are enabled and the joint's body can collide with another body; "
                               "add <flag contact=\"disable\"/> to <option>")
                    return out
    return out


def check_spec(spec: mujoco.MjSpec, path: str | Path) -> None:
    """`ConfigError` (one line) listing what in the parsed MJCF at `path` is not the joint of eq. 28-29."""
    problems = _problems(spec)
    if problems:
        raise ConfigError(f"MJCF {str(path)!r} is not the joint of eq. 28-29: {'; '.join(problems)}")

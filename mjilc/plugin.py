"""The one guard through which every call into a user's code goes (docs/faults.md, "User code").

A user's code enters mjilc in four ways: the import of a plug-in module (``kind = "file.py:Class"``), the
construction of its class, the calls of an ILC update (``update``), a friction learner (``estimate``,
``feedforward``, ``estimates_after``, ``initial_theta``) and a plant (``step``, ``reset``, ...). Every one goes
through `call`, which turns

- an exception of any type, ``SystemExit`` (``sys.exit(3)`` in the module or a method) and ``GeneratorExit``,
- a result of the wrong type, shape or dtype (None, strings, complex numbers, a list of the wrong length),
- a non-finite result (NaN, inf)

into one `mjilc.errors.PluginError` line naming the class, the method and the problem. KeyboardInterrupt (and
`mjilc.learning.driver.Terminated`, a KeyboardInterrupt) passes through unchanged: it is the user's Ctrl-C, not a fault
of the plug-in. A `PluginError` is a `ConfigError`, so one found before the first trial (the module, the
constructor, the signature of ``update``) ends the command with exit 2; during a run `mjilc.learning.driver.drive` ends
the run with status "failed" (exit 1) and keeps the iterations done.

Objects of mjilc's own classes (or of subclasses of them) are not wrapped: they are checked by their owners,
and a subclass keeps the fast paths that test its type (`mjilc.control.batch`). Everything else is wrapped by
`contain_ilc`, `contain_friction` or `contain_plant` in a `Contained` proxy that forwards every attribute and
guards every method call.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import numpy as np

from .errors import PluginError

CAUGHT: tuple[type[BaseException], ...] = (Exception, SystemExit, GeneratorExit)  # all but KeyboardInterrupt


def describe(exc: BaseException) -> str:
    """One line for an exception a plug-in raised: its type and the first line of its message."""
    if isinstance(exc, SystemExit):
        return f"called sys.exit({exc.code!r})"
    text = str(exc).strip().splitlines()
    return f"raised {type(exc).__name__}" + (f": {text[0]}" if text else "")


def is_user(obj: Any) -> bool:
    """Whether `obj` is a user's object: none of the classes of its type's MRO (but `object`) comes from mjilc."""
    return obj is not None and not any(c.__module__.split(".")[0] == "mjilc" for c in type(obj).__mro__[:-1])


def _name(target: Any) -> str:
    cls = target if inspect.isclass(target) else type(target)
    return cls.__qualname__


def call(owner: str, method: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """`fn(*args, **kwargs)`, a method `method` of the user's class `owner`; any exception (`CAUGHT`) becomes
    one `PluginError` line "owner.method raised Type: message"."""
    try:
        return fn(*args, **kwargs)
    except CAUGHT as exc:
        raise PluginError(f"{owner}.{method} {describe(exc)}") from None


def check_array(value: Any, shape: tuple[int, ...] | None, *, where: str) -> np.ndarray:
    """`value` as a finite float array of `shape` (None: any shape), or a `PluginError` naming `where` and the
    problem: None, strings or objects, complex or boolean values, the wrong shape, a NaN or inf (its index)."""
    if value is None:
        raise PluginError(f"{where} returned None; it must return an array of floats" +
                          (f" of shape {shape}" if shape is not None else ""))
    try:
        arr = np.asarray(value)
    except CAUGHT as exc:  # a ragged list, an object whose __array__ raises
        raise PluginError(f"{where} returned a {type(value).__name__} that is not an array ({describe(exc)})") \
            from None
    if arr.dtype.kind not in "fiu":
        what = {"c": "complex numbers", "b": "booleans", "U": "strings", "S": "bytes", "O": "Python objects"}
        raise PluginError(f"{where} returned {what.get(arr.dtype.kind, f'dtype {arr.dtype}')} "
                          f"({type(value).__name__} of dtype {arr.dtype}); it must return real numbers (floats)")
    arr = arr.astype(float, copy=False)
    if shape is not None and arr.shape != tuple(shape):
        raise PluginError(f"{where} returned shape {arr.shape}, expected {tuple(shape)}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        index = np.unravel_index(int(bad[0]), arr.shape) if arr.ndim > 1 else int(bad[0])
        raise PluginError(f"{where} returned a non-finite value ({float(arr.flat[bad[0]])!r}) at index {index} "
                          f"({bad.size} of {arr.size})")
    return arr


def check_signature(obj: Any, method: str, args: tuple, kwargs: dict, *, owner: str) -> None:
    """Refuse (PluginError) a method `obj.method` that cannot be called with `args` and `kwargs` (checked by
    `inspect.signature(...).bind`, nothing called); a signature Python cannot inspect (a builtin) passes."""
    fn = getattr(obj, method, None)
    if not callable(fn):
        raise PluginError(f"{owner} has no {method}() method")
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return
    try:
        sig.bind(*args, **kwargs)
    except TypeError as exc:
        shown = ", ".join([*("u_k", "e_k")[:len(args)], *(f"{k}=" for k in kwargs)])
        raise PluginError(f"{owner}.{method}{sig} cannot be called as {method}({shown}): {exc}") from None


class Contained:
    """A user's object behind the guard: attributes are forwarded, every method call goes through `call`, and
    the methods named in `checks` have their results checked (`checks[name](result, args) -> result`)."""

    def __init__(self, target: Any, role: str, checks: dict[str, Callable[[Any, tuple, str], Any]]) -> None:
        object.__setattr__(self, "_target", target)
        object.__setattr__(self, "_role", role)
        object.__setattr__(self, "_checks", checks)
        object.__setattr__(self, "_owner", _name(target))

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__") or attr in ("_target", "_role", "_checks", "_owner"):
            raise AttributeError(attr)  # copy and pickle look for dunders on an instance not yet filled
        owner = self._owner
        try:
            value = getattr(self._target, attr)
        except AttributeError:
            raise
        except CAUGHT as exc:  # a property that raises
            raise PluginError(f"{owner}.{attr} {describe(exc)}") from None
        if not callable(value) or inspect.isclass(value):
            return value
        check = self._checks.get(attr)

        def guarded(*args: Any, **kwargs: Any) -> Any:
            result = call(owner, attr, value, *args, **kwargs)
            return result if check is None else check(result, args, f"{owner}.{attr}")

        return guarded

    def __setattr__(self, attr: str, value: Any) -> None:
        setattr(self._target, attr, value)

    def __getstate__(self) -> dict:
        return {"target": self._target, "role": self._role, "checks": self._checks}

    def __setstate__(self, state: dict) -> None:
        Contained.__init__(self, state["target"], state["role"], state["checks"])

    def __repr__(self) -> str:
        return f"Contained({self._target!r})"


def _ilc_result(result: Any, args: tuple, where: str) -> np.ndarray:
    return check_array(result, np.shape(args[0]) if args else None, where=where)


def _finite_theta(result: Any, args: tuple, where: str) -> Any:
    """A friction estimate: any object, but if it is numbers they are finite (None is refused)."""
    if result is None:
        raise PluginError(f"{where} returned None; it must return the estimate (an array or a number)")
    try:
        arr = np.asarray(result, dtype=float)
    except (TypeError, ValueError):
        return result  # a structured estimate of the user's own: passed back to the user's own methods
    if not np.all(np.isfinite(arr)):
        check_array(arr, None, where=where)
    return result


def _feedforward(result: Any, args: tuple, where: str) -> np.ndarray:
    ref = args[0] if args else None
    shape = np.shape(getattr(ref, "r", ref)) if ref is not None else None
    return check_array(result, shape, where=where)


def _step(result: Any, args: tuple, where: str) -> tuple[Any, Any]:
    """A plant's (q, qd) after a step: two finite values of the torque's shape."""
    try:
        q, qd = result
    except CAUGHT:
        raise PluginError(f"{where} returned {type(result).__name__}, expected a pair (q, qd)") from None
    shape = np.shape(args[0]) if args else None
    q_arr, qd_arr = (check_array(x, shape, where=f"{where} ({name})") for x, name in ((q, "q"), (qd, "qd")))
    if shape == ():
        return float(q_arr), float(qd_arr)
    return q_arr, qd_arr


ILC_CHECKS = {"update": _ilc_result}
FRICTION_CHECKS = {"estimate": _finite_theta, "initial_theta": _finite_theta, "feedforward": _feedforward}
PLANT_CHECKS = {"step": _step}


def contain_ilc(ilc: Any) -> Any:
    """A user's ILC update behind the guard (mjilc's own returned as they are)."""
    return Contained(ilc, "ILC update", ILC_CHECKS) if is_user(ilc) and not isinstance(ilc, Contained) else ilc


def contain_friction(friction: Any) -> Any:
    """A user's friction learner behind the guard (mjilc's own returned as they are)."""
    if is_user(friction) and not isinstance(friction, Contained):
        return Contained(friction, "friction learner", FRICTION_CHECKS)
    return friction


def contain_plant(plant: Any) -> Any:
    """A user's plant behind the guard (mjilc's own returned as they are)."""
    return Contained(plant, "plant", PLANT_CHECKS) if is_user(plant) and not isinstance(plant, Contained) else plant


def construct(cls: type, key: str, path: str, kwargs: dict[str, Any], *, total_input: bool | None = None) -> Any:
    """`cls(**kwargs)`, a user's ILC class named by `key = "path"`, behind the guard: its options rejected
    (TypeError, ValueError) or any other exception is a one-line `PluginError` naming the key; then the
    signature of its ``update`` is checked against the call the driver makes (``update(u_k, e_k)``, plus
    ``u_total=`` when the object says ``needs_total_input``). Returns the contained object."""
    name = cls.__qualname__
    try:
        obj = cls(**kwargs)
    except TypeError as exc:
        raise PluginError(f'{key} = "{path}": {name}(**options, T, N, n_joints, model) was rejected: {exc}; '
                          "check the approach's options table") from None
    except ValueError as exc:
        raise PluginError(f'{key} = "{path}": {name} rejected its options: {exc}') from None
    except CAUGHT as exc:
        raise PluginError(f'{key} = "{path}": {name}.__init__ {describe(exc)}') from None
    experiments = callable(getattr(obj, "inputs_for_round", None)) and callable(getattr(obj, "take", None))
    if not experiments:
        u = np.zeros(1)
        try:
            needs = bool(getattr(obj, "needs_total_input", False)) if total_input is None else total_input
        except CAUGHT as exc:
            raise PluginError(f'{key} = "{path}": {name}.needs_total_input {describe(exc)}') from None
        try:
            check_signature(obj, "update", (u, u), {"u_total": u} if needs else {}, owner=name)
        except PluginError as exc:
            raise PluginError(f'{key} = "{path}": {exc}') from None
    return contain_ilc(obj)


__all__ = ["CAUGHT", "Contained", "FRICTION_CHECKS", "ILC_CHECKS", "PLANT_CHECKS", "call", "check_array",
           "check_signature", "construct", "contain_friction", "contain_ilc", "contain_plant",
           "describe", "is_user"]

"""The checks of a study that need the env but no simulation, run by
:func:`fpb_env.studies.runner.validate` before the references run and before the out folder
exists.

:func:`check_study` refuses, by name: an env id that is not an ``fpb_env`` id (registered with
the ``FPBBridgeEnv`` entry point); env arguments the env does not take or refuses (the study's,
each variant's bridge, each controller's); a controller path that is not a controller; a
controller's ``params`` that its factory does not take, that give a bool or a string where the
factory's default is a number, or that the factory itself refuses; and a study whose records and
table would exceed the memory budget (``fpb_env.sim.limits``).

A controller is decided from what it is, never by calling an unknown callable: a class with a
``predict`` method, or a Python function whose first parameter is ``env`` (a factory). A
builtin such as ``os.system`` is neither. Only then is it built, once, on an env of the study's
id and env arguments (built without a reset: nothing is simulated), so that its own checks run.

Units: bytes for the sizes.
"""

from __future__ import annotations

import importlib
import inspect
from typing import Any

from ..model import _validate as check
from ..sim.limits import check_bytes, format_bytes
from .controllers import check_controller
from .spec import ControllerSpec, Study

__all__ = ["ROW_BYTES", "check_study"]

#: [bytes] an estimate of one run's share of a study in memory: its result row (measures and
#: peaks as dicts), its task item and its table row
ROW_BYTES = 4096
#: [s] the synthetic records' sample step (``studies.records``)
SYNTHETIC_DT = 0.01


def check_study(study: Study) -> None:
    """Refuse ``study`` by name (``ValueError``) if any check of the module doc fails."""
    _check_env_id(study.env_id)
    _check_size(study)
    _make_env(study, study.env_kwargs, "env_kwargs")
    for v in study.variants:
        if v.bridge is not None:
            _make_env(study, {**study.env_kwargs, "bridge": v.bridge}, f"variant {v.name!r}")
    for c in study.controllers:
        check_controller(c, study.env_id)  # the module and class import, a policy path exists
        where = f"controller {c.name!r}"
        bridge = study.variants[0].bridge
        kw = {**study.env_kwargs, **c.env_kwargs, **({} if bridge is None else {"bridge": bridge})}
        env = _make_env(study, kw, f"{where}: env_kwargs")
        if c.controller is not None:
            _check_controller(c, where, env)


def _check_env_id(env_id: str) -> None:
    import gymnasium

    from ..registration import ENTRY_POINT

    try:
        spec = gymnasium.spec(env_id)
    except gymnasium.error.Error as exc:
        raise ValueError(f"env_id {env_id!r} is not a registered id ({exc})") from None
    if spec.entry_point != ENTRY_POINT:
        raise ValueError(f"env_id {env_id!r} is not an fpb_env id (its entry point is {spec.entry_point!r}, "
                         f"not {ENTRY_POINT!r}); e.g. 'fpb_env/FPBBridge-v1'")  # fmt: skip


def _check_size(study: Study) -> None:
    """The synthetic records' samples and the runs' rows against the memory budget (other
    sources are files already on disk: their count is at least one)."""
    r = study.records
    n_rec = r.n if r.source == "synthetic" else 1
    rec_bytes = 8.0 * n_rec * (r.duration_s / SYNTHETIC_DT + 1) if r.source == "synthetic" else 0.0
    n_runs = float(len(study.variants)) * len(study.controllers) * len(study.seeds) * len(study.ladder.values_g) * n_rec
    check_bytes(rec_bytes + n_runs * ROW_BYTES,
                f"study {study.name!r}: {n_rec:g} records ({format_bytes(rec_bytes)} of samples) and {n_runs:.4g} runs "
                f"(about {format_bytes(ROW_BYTES)} each)",
                "use fewer records, stripes, seeds, variants or controllers")  # fmt: skip


def _make_env(study: Study, kwargs: dict[str, Any], where: str) -> Any:
    """The single env of the study's id with ``kwargs`` (no reset), or a ValueError naming
    ``where``; the tasks run with the dense reward, so the checks do too."""
    import gymnasium

    from ..envs.bridge_env import FPBBridgeEnv  # the id's entry point (_check_env_id)

    try:
        return FPBBridgeEnv(**{**gymnasium.spec(study.env_id).kwargs, **kwargs, "reward": "dense"})
    except (ValueError, TypeError, FileNotFoundError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def _check_controller(c: ControllerSpec, where: str, env: Any) -> None:
    mod_name, _, attr = c.controller.partition(":")
    try:
        obj = getattr(importlib.import_module(mod_name), attr)
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"{where}: cannot import {c.controller!r} ({exc})") from None
    if isinstance(obj, type):
        if not callable(getattr(obj, "predict", None)):
            raise ValueError(f"{where}: {c.controller!r} is a class without a predict method, not a controller")
    elif not inspect.isfunction(obj) or next(iter(inspect.signature(obj).parameters), None) != "env":
        raise ValueError(f"{where}: {c.controller!r} is not a controller: give a class with a predict method, or "
                         "a factory function whose first parameter is env")  # fmt: skip
    try:
        sig = inspect.signature(obj)
        sig.bind(env, **c.params)
    except TypeError as exc:
        raise ValueError(f"{where}: params {check.show(c.params)} do not fit {c.controller!r} ({exc})") from None
    except ValueError:
        sig = None  # no signature to read: the build below checks
    for key, value in c.params.items():
        p = None if sig is None else sig.parameters.get(key)
        if p is not None and check.is_number(p.default) and not check.is_number(value):
            raise ValueError(f"{where}: params[{key!r}] must be a number (the default is {check.show(p.default)}), "
                             f"got {check.show(value)} ({type(value).__name__})")  # fmt: skip
    try:
        obj(env, **c.params)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{where}: {c.controller!r} refuses params {check.show(c.params)}: {exc}") from None

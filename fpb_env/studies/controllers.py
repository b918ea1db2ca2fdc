"""A study's controllers: ``"module:Class"`` factories and saved policies, checked before any
work starts (:func:`check_controller`) and built only inside a task (:func:`build_controller`).

Units: none.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any

from .spec import ControllerSpec

__all__ = ["SKIP_KWARGS", "build_controller", "check_controller", "controller_env_kwargs", "policy_run"]

#: a policy run's config.json env arguments that an evaluation does not take over (it sets its
#: own records, window and capacity)
SKIP_KWARGS = ("ground_motions", "pga_range_g", "displacement_capacity", "tail_duration", "render_mode")


def _factory(spec: ControllerSpec) -> Any:
    mod_name, _, attr = spec.controller.partition(":")
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as exc:
        raise ValueError(f"controller {spec.name!r}: cannot import module {mod_name!r} ({exc})") from None
    obj = getattr(mod, attr, None)
    if obj is None or not callable(obj):
        raise ValueError(f"controller {spec.name!r}: {mod_name!r} has no controller {attr!r}")
    return obj


def policy_run(path: str | Path) -> tuple[Path, dict[str, Any], dict[str, Any]]:
    """``(run folder, its config.json, its env arguments without SKIP_KWARGS)`` of a saved
    policy: the model's own folder, or its parent for ``best_model/`` and ``checkpoints/``
    (empty dicts without a ``config.json``)."""
    path = Path(path)
    base = path if path.is_dir() else path.parent
    run = next((d for d in (base, base.parent) if (d / "config.json").is_file()), base)
    cfg_path = run / "config.json"
    cfg = json.loads(cfg_path.read_text()) if cfg_path.is_file() else {}
    kw = {k: v for k, v in (cfg.get("env_kwargs") or {}).items() if k not in SKIP_KWARGS}
    return run, cfg, kw


def _config(spec: ControllerSpec) -> dict[str, Any]:
    return policy_run(spec.policy)[1]


def check_controller(spec: ControllerSpec, env_id: str) -> None:
    """Refuse, by name, a controller that cannot be built: an unknown module or class, a policy
    path that does not exist, or a policy trained on another env id than ``env_id``."""
    if spec.controller is not None:
        _factory(spec)
        return
    path = Path(spec.policy)
    if not path.exists():
        raise ValueError(f"controller {spec.name!r}: policy {str(path)!r} does not exist")
    trained = _config(spec).get("env")
    if trained and trained != env_id:
        raise ValueError(f"controller {spec.name!r}: policy {str(path)!r} was trained on {trained!r}, "
                         f"the study runs {env_id!r}")  # fmt: skip


def controller_env_kwargs(spec: ControllerSpec) -> dict[str, Any]:
    """The env arguments of ``spec``'s runs: a policy's training env arguments (its
    ``config.json``, e.g. ``control_dt``), then the spec's own ``env_kwargs``."""
    kw = policy_run(spec.policy)[2] if spec.policy is not None else {}
    return {**kw, **spec.env_kwargs}


def build_controller(spec: ControllerSpec, runner: Any) -> Any:
    """The controller of ``spec`` for a :class:`fpb_env.benchmark.BatchRunner`: the factory built
    on the runner's env, or the loaded policy (as numpy where that reproduces it; loading one
    imports stable-baselines3 and torch, the ``[rl]`` extra)."""
    if spec.controller is not None:
        return runner.controller(_factory(spec), spec.params)
    from ..benchmark.fast_policy import numpy_policy
    from ..benchmark.policy import load_policy

    pol = load_policy(spec.policy)
    return numpy_policy(pol) or pol

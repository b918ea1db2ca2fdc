"""A saved run's agent-side action map, as an evaluation applies it to the loaded policy.

A run trained through an action-map wrapper (its ``env_wrapper``, e.g.
``agents.action_maps.LogLevelAction``) has a policy whose outputs are not env actions: the
evaluation must map them as the wrapper did. The log-level map is

    s = clip(center * 10 ** (decades * clip(a, -1, 1)), 0, 1),    a_env = 2 s - 1

(see :mod:`agents.action_maps`, whose wrappers call :func:`log_level`). The wrapper paths below
are names read from a run's ``config.json`` / ``config.yml``, not imports: the library never
imports ``agents``.

Units: levels and actions [-].
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["POLICY_ACTION_MAPS", "action_map_of", "check_log_level", "log_level", "parse_wrappers"]


def check_log_level(center: Any, decades: Any) -> tuple[float, float]:
    """``(center, decades)`` of a log-level map as floats; ``ValueError`` naming a bad one
    (``center`` a level in (0, 1], ``decades`` a positive finite number)."""
    for name, v in (("center", center), ("decades", decades)):
        if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating) \
                or not np.isfinite(v) or v <= 0:  # fmt: skip
            raise ValueError(f"LogLevelAction {name} must be a positive finite number, got {v!r}")
    if center > 1:
        raise ValueError(f"LogLevelAction center must be a level in (0, 1], got {center!r}")
    return float(center), float(decades)


def log_level(action: np.ndarray, center: float, decades: float) -> np.ndarray:
    """The env action ``2 s - 1`` of the policy output ``action`` (see the module doc)."""
    a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    s = np.clip(center * 10.0 ** (decades * a), 0.0, 1.0)
    return (2.0 * s - 1.0).astype(np.float32)


def _log_level_map(kw: dict[str, Any]) -> Callable[[np.ndarray], np.ndarray]:
    c, d = check_log_level(kw.get("center", 0.1), kw.get("decades", 1.0))
    return lambda action: log_level(action, c, d)


#: the action-map wrappers by their ``env_wrapper`` path -> the maker of the map from the
#: wrapper's kwargs (``agents.action_maps.ACTION_MAPS`` lists the same paths)
POLICY_ACTION_MAPS: dict[str, Callable[[dict[str, Any]], Callable[[np.ndarray], np.ndarray]]] = {
    "agents.action_maps.LogLevelAction": _log_level_map,
}


def parse_wrappers(spec: Any) -> list[tuple[str, dict[str, Any]]]:
    """The zoo's ``env_wrapper`` value (a dotted class path, a ``{path: kwargs}`` dict, or a
    list of these) as a list of ``(path, kwargs)``."""
    if not spec:
        return []
    items = spec if isinstance(spec, list) else [spec]
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            ((path, kw),) = item.items()
            out.append((path, dict(kw or {})))
        else:
            raise ValueError(f"env_wrapper entries are 'module.Class' or {{path: kwargs}}: {item!r}")
    return out


def action_map_of(wrappers: list[tuple[str, dict[str, Any]]]) -> Callable[[np.ndarray], np.ndarray] | None:
    """The env-action function of the action-map entry of ``wrappers`` (the parsed
    ``env_wrapper`` of a run), or None if it has none; more than one is refused."""
    maps = [(POLICY_ACTION_MAPS[path], dict(kw or {})) for path, kw in wrappers if path in POLICY_ACTION_MAPS]
    if not maps:
        return None
    if len(maps) > 1:
        raise ValueError(f"more than one action map in env_wrapper: {[p for p, _ in wrappers]}")
    make, kw = maps[0]
    return make(kw)

"""Registration of the ``fpb_env`` environments with Gymnasium.

``import fpb_env`` calls :func:`register_envs` (the v0, v1 and bidirectional ids, and the control
suite's task ids of :data:`TASK_ENVS`), so
``gymnasium.make("fpb_env/FPBBridge-v0")``
works after the import, and ``gymnasium.make("fpb_env:fpb_env/FPBBridge-v0")`` without it.
Every id also has a ``vector_entry_point``, the native
:class:`fpb_env.envs.vector_env.FPBBridgeVectorEnv`: ``gymnasium.make_vec(id, num_envs=N)`` (and
``vectorization_mode="vector_entry_point"``) builds it; ``"sync"`` and ``"async"`` still wrap
N copies of the single env.
"""

from __future__ import annotations

from typing import Any

import gymnasium

ENTRY_POINT = "fpb_env.envs.bridge_env:FPBBridgeEnv"
VECTOR_ENTRY_POINT = "fpb_env.envs.vector_env:FPBBridgeVectorEnv"
MAX_EPISODE_STEPS = 100_000  # safety cap only: 2000 s at control_dt = 0.02 s
ENV_KWARGS: dict[str, dict[str, Any]] = {
    "fpb_env/FPBBridge-v0": {"control": "abutment"},
    "fpb_env/FPBBridgeFriction-v0": {"control": "friction"},
    "fpb_env/FPBBridgeCombined-v0": {"control": "both"},
}
#: v1: the benchmark reward (the return is minus the mean criterion), the running peaks and
#: the applied level observed, a first-order actuator lag of 0.02 s (a semi-active device's
#: eta = 50 1/s, Dyke et al. 1996)
V1_KWARGS: dict[str, Any] = {"reward": "benchmark", "observe_peaks": True, "actuator_tau": 0.02}
V1_ENV_KWARGS: dict[str, dict[str, Any]] = {
    "fpb_env/FPBBridge-v1": {"control": "abutment", **V1_KWARGS},
    "fpb_env/FPBBridgeFriction-v1": {"control": "friction", **V1_KWARGS},
    "fpb_env/FPBBridgeCombined-v1": {"control": "both", **V1_KWARGS},
}
V1_IDS: tuple[str, ...] = tuple(V1_ENV_KWARGS)
#: the control suite's task ids (``fpb_env.benchmark.tasks``): their own entry points, no native
#: vector env (``fpb_env.envs.recentre``, ``fpb_env.envs.yielding``)
TASK_ENVS: dict[str, tuple[str, dict[str, Any]]] = {
    "fpb_env/FPBBridgeRecentre-v0": ("fpb_env.envs.recentre:FPBBridgeRecentreEnv",
                                     {"control": "friction", **V1_KWARGS}),
    # the bridge is fpb_env.benchmark.tasks.YIELD_BRIDGE (the references' too)
    "fpb_env/FPBBridgeYield-v0": ("fpb_env.envs.yielding:FPBBridgeYieldEnv",
                                  {"control": "abutment", **V1_KWARGS, "bridge": {"pier_hinge": "non_ductile"}}),
}
ENV_IDS: tuple[str, ...] = tuple(ENV_KWARGS)
#: the bidirectional bridge (issue 21): both abutment devices, the FEMA P695 far-field pairs
ENV2D_ENTRY_POINT = "fpb_env.envs.bridge2d_env:FPBBridge2DEnv"
ENV2D_VECTOR_ENTRY_POINT = "fpb_env.envs.vector2d_env:FPBBridge2DVectorEnv"
ENV2D_KWARGS: dict[str, dict[str, Any]] = {
    "fpb_env/FPBBridge2D-v0": {"action": "devices", "ground_motions": "fema-farfield"},
}
ENV2D_IDS: tuple[str, ...] = tuple(ENV2D_KWARGS)


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS`, :data:`V1_IDS` and :data:`ENV2D_IDS` not yet in
    ``gymnasium.registry`` (idempotent).

    With a v1 id registered, Gymnasium's ``make`` of the matching v0 id warns that it "is out
    of date" (a ``DeprecationWarning``, Gymnasium's own advice, as for ``CartPole-v0``); the
    v0 ids still build exactly the v0 env.
    """
    _register(ENV_KWARGS)
    _register(V1_ENV_KWARGS)
    _register(ENV2D_KWARGS, ENV2D_ENTRY_POINT, ENV2D_VECTOR_ENTRY_POINT)
    for env_id, (entry, kwargs) in TASK_ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry, max_episode_steps=MAX_EPISODE_STEPS, kwargs=dict(kwargs))


def register_v1_envs() -> None:
    """Register the v1 ids (:data:`V1_IDS`; idempotent; :func:`register_envs` does it too)."""
    _register(V1_ENV_KWARGS)


def _register(table: dict[str, dict[str, Any]], entry_point: str = ENTRY_POINT,
              vector_entry_point: str = VECTOR_ENTRY_POINT) -> None:
    for env_id, kwargs in table.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=entry_point,
            vector_entry_point=vector_entry_point,
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=dict(kwargs),
        )

"""Gymnasium environments of ``fpb_env`` (registered by ``fpb_env.registration.register_envs``)."""

from __future__ import annotations

from .bridge_env import FPBBridgeEnv
from .wrappers import DiscreteLevels

__all__ = ["DiscreteLevels", "FPBBridgeEnv"]

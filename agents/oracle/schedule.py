"""A time-indexed device level: ``K`` equal segments of the episode window, a level each.

:class:`LevelSchedule` is a controller (SB3 ``predict``, per-row state) that commands, in control
step ``k`` of an episode of ``n`` steps, the level of segment ``min(k K // n, K - 1)``. It is
non-causal by design: the levels are chosen knowing the whole record (the clairvoyant schedule
of :mod:`agents.oracle`). Batched through :func:`agents.evaluation.run_batch`, each row may
run its own levels: the ``payload`` of its episode (``assign``); the episode length comes from
the reset info (``"n_steps"``). With one segment it is a constant level, and its actions are then
exactly those of :class:`agents.ConstantLevel`.

Levels are normalised device capacities [-] in [0, 1].
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..base import Controller


def _levels_of(name: str, levels: Any, K: int | None = None) -> np.ndarray:
    try:
        lv = np.asarray(levels, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a sequence of levels in [0, 1], got {levels!r}") from None
    if lv.size == 0 or not np.all((lv >= 0.0) & (lv <= 1.0)):
        raise ValueError(f"{name} must be levels in [0, 1], got {levels!r}")
    if K is not None and lv.size not in (1, K):
        raise ValueError(f"{name} must have 1 or {K} levels, got {lv.size}")
    return lv if K is None or lv.size == K else np.full(K, lv[0])


class LevelSchedule(Controller):
    """Device levels held over ``K`` equal time segments of each episode.

    Parameters
    ----------
    env : gymnasium.Env, optional
        An env with an abutment device (or the layout arguments of :class:`agents.base.Controller`).
    levels : sequence of float
        The ``K`` levels [-] in [0, 1] of every episode whose ``assign`` payload is None.
    episode_steps : int, optional
        The episode length in control steps when no ``assign`` gives it (single-env use);
        needed for ``K > 1``.
    """

    drives = ("device",)

    def __init__(self, env: Any = None, levels: Sequence[float] = (0.0,), episode_steps: int | None = None,
                 **layout: Any) -> None:  # fmt: skip
        lv = _levels_of("levels", levels)
        if episode_steps is not None and (isinstance(episode_steps, bool) or int(episode_steps) < 1):
            raise ValueError(f"episode_steps must be a positive integer, got {episode_steps!r}")
        self.params = {"levels": lv.tolist(), "episode_steps": episode_steps}
        self.K = lv.size
        self._default = lv
        self._lv = np.zeros((0, self.K))
        self._k = np.zeros(0, dtype=np.int64)
        self._n = np.zeros(0, dtype=np.int64)
        super().__init__(env, **layout)

    def _ensure(self, n: int) -> None:
        if n != self._n_envs:
            self._lv = np.tile(self._default, (n, 1))
            self._k = np.zeros(n, dtype=np.int64)
            self._n = np.full(n, self.params["episode_steps"] or 0, dtype=np.int64)
        super()._ensure(n)

    def reset(self, mask: np.ndarray | None = None) -> None:
        """Back to the first segment for all rows, or those where ``mask`` is True."""
        super().reset(mask)
        if self._n_envs:
            self._k[slice(None) if mask is None else np.asarray(mask, dtype=bool)] = 0

    def assign(self, n_rows: int, rows: np.ndarray, payloads: Sequence[Any], infos: Sequence[dict]) -> None:
        """Rows ``rows`` of a batch of ``n_rows`` start episodes: their levels (a payload of 1 or
        ``K`` levels, None for the default) and lengths (``info["n_steps"]``)."""
        self._ensure(int(n_rows))
        for r, p, info in zip(np.asarray(rows).tolist(), payloads, infos, strict=True):
            self._lv[r] = self._default if p is None else _levels_of("a payload", p, self.K)
            self._n[r] = int(info["n_steps"])
            self._k[r] = 0

    def _levels(self, obs: np.ndarray) -> dict[str, np.ndarray]:
        K = self.K
        if K > 1 and np.any(self._n <= 0):
            raise ValueError("LevelSchedule with K > 1 needs the episode length: pass episode_steps, "
                             "or run it through agents.evaluation.run_batch")  # fmt: skip
        seg = np.minimum(self._k * K // np.maximum(self._n, 1), K - 1)
        s = self._lv[np.arange(self._lv.shape[0]), seg]
        self._k += 1
        return {"device": s}

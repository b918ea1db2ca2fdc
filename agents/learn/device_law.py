"""The residual device law that the direct policy search tunes on a device task (the yielding
piers, ``fpb_env/FPBBridgeYield-v0``): the train-tuned passive device level plus a learned linear
correction on a few bounded causal features.

    s = clip(s_passive + theta . f(obs, history), 0, 1)

so ``theta = 0`` **is** the passive setting (the same float64 level, hence the same action, as
:class:`~fpb_env.benchmark.passive.ConstantLevel` at ``s_passive``). It is the device twin of
:class:`~agents.learn.law.ResidualFrictionLaw`, with features that span the device's causal law
families of :mod:`agents.headroom.grids` (the intensity ratchets, the ratchet on the observed
pier ductility, the deck-displacement feedback and ratchet, the release after the shaking). The
features (:data:`DEVICE_FEATURES`, each in [0, 1]):

* ``bias`` -- 1 (a shift of the constant level);
* ``intensity`` -- ``min(peak |ag| / 1 g, 1)``, a ratchet on the running peak ground
  acceleration (the yielding task's causal ceiling is ``0.1 (peak |ag| / 0.3 g)``: weight 1/3);
* ``intensity_sqrt`` -- its square root (the ratchets of exponent 0.5);
* ``ductility`` -- ``min(max(mu_obs - 1, 0), 1)``, ``mu_obs`` the observed running peak pier
  displacement ductility (``peak_pier_ductility``): 0 until a pier yields;
* ``disp_peak`` -- ``min(peak |u| / 0.2 m, 1)``, the observed running peak deck displacement;
* ``released`` -- 1 once ``|ag|`` has stayed below 0.1 x its running peak for 3 s (the strong
  shaking is over; back to 0 if it returns), as ``StructuredLaw``'s release.

**A ratchet with a release.** The four running measures never decrease, so with their weights
>= 0 the level never falls while the ground shakes; the release's weight <= 0 only lowers it
once the shaking is over. The search keeps the weights there (:meth:`ResidualDeviceLaw.theta_map`,
:data:`THETA_LOWER`, :data:`THETA_UPPER`): the test records (near-field, up to about 1 g) are
stronger than the training ones, and a level that a learned negative weight lowers on a strong
record is what extrapolates worst (the first search, with free weights and a state feedback on
``|u|``, scored 0.43-0.93 on test against the passive's 0.55: ``models/README.md``). The law
itself takes any finite weights.

Each row of a batch has its own ``theta`` (:meth:`ResidualDeviceLaw.assign`, from the episode's
payload), so a whole CMA-ES population runs in one batched call on the same episodes.

Units: ``s`` [-]; the feature scales as stated ([g], [m], [s]); ductility [-].
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fpb_env.units import STANDARD_GRAVITY

from .law import ResidualLaw, check_weights

DEVICE_FEATURES = ("bias", "intensity", "intensity_sqrt", "ductility", "disp_peak", "released")
#: the search's bounds on the weights (module doc): the ratchets' >= 0, the release's <= 0
THETA_LOWER = np.array([-np.inf, 0.0, 0.0, 0.0, 0.0, -np.inf])
THETA_UPPER = np.array([np.inf, np.inf, np.inf, np.inf, np.inf, 0.0])
AG_REF_DEVICE = 1.0  # [g] the intensity's scale (the test records' peaks reach about 1 g)
U_PEAK_REF = 0.2  # [m] the running peak deck displacement's scale
MU_SPAN = 1.0  # [-] ductility above 1 over which the feature rises to 1


class ResidualDeviceLaw(ResidualLaw):
    """``s = clip(s_passive + theta . f, 0, 1)`` on the abutment device (module doc).

    Parameters
    ----------
    env : gymnasium.Env
        A device env with pier hinges (its observation has ``peak_pier_ductility``) and
        ``control_dt``.
    passive : float
        The passive level ``s_passive`` [-] in [0, 1] (``theta = 0`` holds it).
    theta : sequence of float, optional
        The weights of :data:`DEVICE_FEATURES` [-] (default zeros), for rows with no payload.
    control_dt : float, optional
        The control step [s]; default the env's.
    """

    drives = ("device",)
    channel = "device"
    requires = ("peak_deck_disp", "ground_acc", "peak_pier_ductility")
    features_names = DEVICE_FEATURES

    @staticmethod
    def theta_map(x: np.ndarray) -> np.ndarray:
        """The search's coordinates ``x`` to weights within :data:`THETA_LOWER`, :data:`THETA_UPPER`,
        by reflection at the bounds (continuous; ``x = 0`` is ``theta = 0``, the passive)."""
        t = np.asarray(x, dtype=float).copy()
        lo, hi = np.isfinite(THETA_LOWER), np.isfinite(THETA_UPPER)
        t[lo] = THETA_LOWER[lo] + np.abs(t[lo] - THETA_LOWER[lo])
        t[hi] = THETA_UPPER[hi] - np.abs(THETA_UPPER[hi] - t[hi])
        return t

    def features(self, obs: np.ndarray) -> np.ndarray:
        """The feature matrix ``(n, len(DEVICE_FEATURES))`` of a batch (updates the running state)."""
        released = self.released(self.value(obs, "ground_acc"))
        f = np.empty((obs.shape[0], len(DEVICE_FEATURES)))
        f[:, 0] = 1.0
        f[:, 1] = np.minimum(self._state["a_max"] / (AG_REF_DEVICE * STANDARD_GRAVITY), 1.0)
        f[:, 2] = np.sqrt(f[:, 1])
        mu = obs[:, self._col["peak_pier_ductility"]]  # the entry's own value is the ductility [-]
        f[:, 3] = np.minimum(np.maximum(mu - 1.0, 0.0) / MU_SPAN, 1.0)
        f[:, 4] = np.minimum(np.abs(self.value(obs, "peak_deck_disp")) / U_PEAK_REF, 1.0)
        f[:, 5] = released
        return f


def check_device_theta(theta: Any) -> np.ndarray:
    """``theta`` of :class:`ResidualDeviceLaw` (:func:`~agents.learn.law.check_weights` of
    :data:`DEVICE_FEATURES`)."""
    return check_weights(theta, DEVICE_FEATURES)

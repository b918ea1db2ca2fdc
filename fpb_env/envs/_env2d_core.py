"""What every front end of the bidirectional env shares: the episode draw, the capacities, the
measurement, the reward and the infos, written once on row-batched arrays.

A front end (``FPBBridge2DEnv``: one row; ``FPBBridge2DVectorEnv``: one row per sub-env) keeps
per row the applied levels ``level``, the previous action ``a_prev`` and the running peaks ``pk``
and calls :meth:`Env2DCore.capacities` before its stepper advances and :meth:`Env2DCore.measure`
on the packed states of the substeps after it. Every product of a map with the states is taken
row by row (:func:`row_products`: an elementwise product and a sum along the contiguous last
axis, no BLAS), so a row's result does not depend on how many rows are stacked: the single env
and the vector env agree bit for bit on the same stepper output.

Running peaks ``pk`` (per row): ``|P s|`` maxima (VP x, VP y by pier, sliding x, y by bearing,
device force x, y), then the resultants: ``VPR`` by pier, ``DBR`` (bearing sliding, deck minus
pier top) by bearing, ``FDR`` (the two devices' force). The criterion's peaks ``M`` are
``(max_i VPR_i, max_b DBR_b, FDR)``. Units: SI inside, kN and cm in the infos and peaks.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

import numpy as np
from gymnasium import spaces

from ..benchmark.criterion import N_TERMS, reward_inverses
from ..model._validate import show
from ..units import CM, KN
from ._env2d_config import ACT, LEVEL, LIN, PEAK, STUCK, Env2DConfig, build_maps, check_options, episode_steps
from ._env2d_motion import Draw, check_pair_length, pick_pair

STEP_KEYS = ("time", "reward_shear", "reward_disp", "reward_force", "reward_termination",
             "pier_shear_kN", "bearing_disp_cm", "device_force_kN")  # fmt: skip
CACHE_SIZE = 256  # references kept per env (keyed by the episode's ag)


def row_products(M: np.ndarray, S: np.ndarray) -> np.ndarray:
    """``S @ M.T`` row by row, ``(N, n_s) -> (N, n_rows)``, by an elementwise product summed along
    the contiguous last axis: each row's sums are the same whatever ``N`` (BLAS may not be)."""
    return (S[:, None, :] * M[None, :, :]).sum(axis=2)


class Env2DCore:
    """The configuration compiled for stepping, and the episode logic of every front end.

    Attributes
    ----------
    config : Env2DConfig
    maps : Maps
        The control, observation and peak maps (``_env2d_config.build_maps``).
    action_space, observation_space : gymnasium.spaces.Box
    observation_labels : tuple of str
    observation_scales : dict
        The physical scale [SI] each observation entry is divided by.
    """

    def __init__(self, config: Env2DConfig) -> None:
        from ..biaxial import Stepper2D

        self.config = c = config
        m = c.model
        #: the references' stepper; its layout maps the stepper's own coordinates to physical ones
        self.ref_stepper = Stepper2D(m, c.dt)
        self.maps = mp = build_maps(c, self.ref_stepper.layout)
        self.q = m.x.n_friction + m.y.n_friction
        self.n_s = mp.P.shape[1]
        self.n_act, self.n_obs = mp.n_act, mp.kind.size
        self.decay = float(np.exp(-c.dt / c.actuator_tau)) if c.actuator_tau > 0.0 else 0.0
        self._ctrl_j = np.flatnonzero(mp.ctrl >= 0)
        self._ctrl_a = mp.ctrl[self._ctrl_j]
        self._lo_c, self._width_c = mp.lo[self._ctrl_j], (mp.hi - mp.lo)[self._ctrl_j]
        n_p, nb = mp.n_piers, mp.n_bearings
        self.n_pk = mp.P.shape[0] + n_p + nb + 1
        self._vp = (np.arange(n_p), n_p + np.arange(n_p))
        self._db = (2 * n_p + np.arange(nb), 2 * n_p + nb + np.arange(nb))
        self._fd = (2 * n_p + 2 * nb, 2 * n_p + 2 * nb + 1)
        n0 = mp.P.shape[0]
        self._i_vpr, self._i_dbr, self._i_fdr = slice(n0, n0 + n_p), slice(n0 + n_p, n0 + n_p + nb), n0 + n_p + nb
        self._stuck_j = mp.index[mp.kind == STUCK]
        #: where each kind of observation entry goes, and the linear rows' order
        self._o_at = tuple(np.flatnonzero(mp.kind == k) for k in (LIN, STUCK, ACT, PEAK, LEVEL))
        self._o_lin_rows = mp.index[self._o_at[0]]
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.n_act,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.n_obs,), dtype=np.float32)
        self.observation_labels = mp.labels
        self.observation_scales = mp.scales
        self.references = References(self)

    # --- episodes -----------------------------------------------------------------------------
    def check_options(self, options: Any) -> dict[str, Any]:
        """Validate reset options before anything is reset (unknown keys, a bad PGA, angle or
        record name raise)."""
        options = check_options(options)
        gm = options.get("ground_motion")
        if gm is not None:  # a bad name or type raises here, before any reset
            pick_pair(np.random.default_rng(0), {"ground_motion": gm, "pga_g": None, "incidence_deg": 0.0},
                      self.config.pairs, None, 1.0, "firm", 0.0)  # fmt: skip
        return options

    def draw(self, rng: np.random.Generator, options: dict[str, Any]) -> Draw:
        """The episode's pair, angle and ``ag`` ``(n_steps + 1, 2)`` on the dt grid, drawn with
        ``rng`` (``_env2d_motion.pick_pair``) or taken from ``options``."""
        c = self.config
        pair, seed, theta = pick_pair(rng, options, c.pairs, c.pga_range_g, c.synthetic_duration,
                                      c.synthetic_site, c.incidence_deg)  # fmt: skip
        check_pair_length(pair, c.control_dt, "the episode's ground motion")
        n_ctrl = episode_steps(pair.duration, c.tail_duration, c.control_dt)
        ag = np.ascontiguousarray(pair.sample(np.arange(n_ctrl * c.substeps + 1) * c.dt, theta))
        return Draw(pair, seed, theta, ag, n_ctrl)

    def reset_info(self, d: Draw) -> dict[str, Any]:
        """The ``info`` of a reset."""
        return {"ground_motion": d.pair.name, "pga_g": d.pair.pga / 9.80665, "incidence_deg": d.incidence_deg,
                "record_seed": d.record_seed, "n_steps": d.n_ctrl, "time": 0.0}  # fmt: skip

    def inverse(self, d: Draw) -> np.ndarray:
        """The criterion's weights ``[1 / VP_iso, 1 / DBR_iso, 1 / FDR_hinged]`` of the episode."""
        return self.references.inverse(d.ag, d.pair.name)

    # --- stepping -----------------------------------------------------------------------------
    def checked_actions(self, action: Any, shape: tuple[int, ...]) -> np.ndarray:
        """``action`` as float64 of ``shape`` (a ``(N,)`` array for one entry per row is not
        taken: the actions have 2 or 3 entries), clipped to [-1, 1]; a wrong shape or a non-finite
        entry raises ``ValueError`` before anything is stepped."""
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be an array of shape {shape}, got {show(action)}") from None
        if a.shape != shape:
            raise ValueError(f"action must have shape {shape}, got shape {a.shape}: {show(action)}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {show(action)}")
        return np.clip(a, -1.0, 1.0).reshape(-1, self.n_act)

    def capacities(self, a: np.ndarray, level: np.ndarray, cap: np.ndarray) -> None:
        """The multipliers ``cap`` ``(N, substeps, q)`` of one control step under the clipped
        actions ``a`` ``(N, n_act)``; ``level`` (N, n_act), the applied levels, is advanced in
        place (first-order lag, exact per substep; the capacity of a substep is the level at its
        end)."""
        cmd = 0.5 * (a + 1.0)
        d = self.decay
        sub = cap.shape[1]
        levels = np.empty((a.shape[0], sub, a.shape[1]))
        for j in range(sub):
            level[:] = cmd + (level - cmd) * d if d > 0.0 else cmd
            levels[:, j] = level
        cap[:] = 1.0
        cap[:, :, self._ctrl_j] = self._lo_c + levels[:, :, self._ctrl_a] * self._width_c

    def quantities(self, S: np.ndarray) -> np.ndarray:
        """Per row of packed states ``S`` (N, n_s), the peak quantities (``pk``'s layout)."""
        Y = row_products(self.maps.P, S)
        vx, vy = self._vp
        bx, by = self._db
        fx, fy = self._fd
        out = np.empty((S.shape[0], self.n_pk))
        n0 = Y.shape[1]
        np.abs(Y, out=out[:, :n0])
        out[:, self._i_vpr] = np.sqrt(Y[:, vx] ** 2 + Y[:, vy] ** 2)
        out[:, self._i_dbr] = np.sqrt(Y[:, bx] ** 2 + Y[:, by] ** 2)
        out[:, self._i_fdr] = np.sqrt(Y[:, fx] ** 2 + Y[:, fy] ** 2)
        return out

    def criterion_peaks(self, pk: np.ndarray) -> np.ndarray:
        """``M`` (N, 3): ``max_i VPR_i``, ``max_b DBR_b`` and ``FDR`` of running peaks ``pk``."""
        out = np.empty((pk.shape[0], 3))
        out[:, 0] = pk[:, self._i_vpr].max(axis=1)
        out[:, 1] = pk[:, self._i_dbr].max(axis=1)
        out[:, 2] = pk[:, self._i_fdr]
        return out

    def finish(self, step_max: np.ndarray, pk: np.ndarray, inv: np.ndarray, k: np.ndarray,
               n_ctrl: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
        """Fold a control step's maxima ``step_max`` (N, n_pk) into ``pk`` (in place) and return
        the rewards (N,), terminations (N,) and the step-info rows ``(len(STEP_KEYS), N)``; ``k``
        is the number of control steps done (this one included)."""
        c = self.config
        M0 = self.criterion_peaks(pk)
        np.maximum(pk, step_max, out=pk)
        M1 = self.criterion_peaks(pk)
        terms = -(M1 - M0) * inv / N_TERMS
        over = step_max[:, self._i_dbr].max(axis=1) > c.displacement_capacity
        pen = np.where(over, -c.termination_penalty, 0.0)
        reward = terms[:, 0] + terms[:, 1] + terms[:, 2] + pen
        info = np.stack([k * c.control_dt, terms[:, 0], terms[:, 1], terms[:, 2], pen,
                         step_max[:, self._i_vpr].max(axis=1) / KN, step_max[:, self._i_dbr].max(axis=1) / CM,
                         step_max[:, self._i_fdr] / KN])  # fmt: skip
        return reward, over | (k >= n_ctrl), info

    def observe(self, S: np.ndarray, status: np.ndarray, a_prev: np.ndarray, pk: np.ndarray,
                level: np.ndarray) -> np.ndarray:  # fmt: skip
        """The float32 observations (N, n_obs) of the packed states ``S`` (N, n_s) with the
        friction status ``status`` (N, q), the previous actions, the peaks and the levels."""
        val = np.empty((S.shape[0], self.n_obs))
        lin, stuck, act, peak, lev = self._o_at
        val[:, lin] = row_products(self.maps.L, S)[:, self._o_lin_rows]
        val[:, stuck] = status[:, self._stuck_j] == 0
        val[:, act] = a_prev
        val[:, peak] = self.criterion_peaks(pk)
        if lev.size:  # the actuator's state (without a lag it is the action)
            val[:, lev] = level
        with np.errstate(over="ignore"):
            return (val * self.maps.inv_scale).astype(np.float32)

    def initial_obs(self, ag0: np.ndarray) -> np.ndarray:
        """The observation (n_obs,) at rest at t = 0 with ground acceleration ``ag0`` (2,)."""
        S = np.zeros((1, self.n_s))
        S[0, -2:] = ag0
        mp = self.maps
        return self.observe(S, np.zeros((1, self.q), dtype=np.int8), mp.a0[None], np.zeros((1, self.n_pk)),
                            mp.level0[None])[0]  # fmt: skip

    def pack(self, z: np.ndarray, f: np.ndarray, ag: np.ndarray, out: np.ndarray) -> np.ndarray:
        """The packed states ``[z, f, ag]`` of rows into ``out`` (N, n_s); ``z`` in the stepper's
        own coordinates (``Stepper2D.Z``, ``BatchStepper2D.z``)."""
        a, b = z.shape[1], z.shape[1] + self.q
        out[:, :a], out[:, a:b], out[:, b:] = z, f, ag
        return out

    def peaks(self, pk: np.ndarray) -> dict[str, float]:
        """The episode peaks of one row's ``pk``: ``VP{i}_x``, ``VP{i}_y`` [kN], ``S{b}_x``,
        ``S{b}_y`` (bearing sliding) [cm], ``FD_x``, ``FD_y`` [kN], and the resultants ``VPR{i}``
        [kN], ``DBR{b}`` [cm], ``FDR`` [kN]."""
        mp = self.maps
        p = pk.tolist()
        out: dict[str, float] = {}
        n, nb = mp.n_piers, mp.n_bearings
        for d, k in (("x", 0), ("y", 1)):
            for i in range(n):
                out[f"VP{i + 1}_{d}"] = p[self._vp[k][i]] / KN
        for d, k in (("x", 0), ("y", 1)):
            for b in range(nb):
                out[f"S{b + 1}_{d}"] = p[self._db[k][b]] / CM
        out["FD_x"], out["FD_y"] = p[self._fd[0]] / KN, p[self._fd[1]] / KN
        n0 = mp.P.shape[0]
        for i in range(n):
            out[f"VPR{i + 1}"] = p[n0 + i] / KN
        for b in range(nb):
            out[f"DBR{b + 1}"] = p[n0 + n + b] / CM
        out["FDR"] = p[n0 + n + nb] / KN
        return out


class References:
    """The isolated (devices at 0) and hinged (devices at 1) references of the criterion, with the
    bearings at multiplier 1, no lag and no displacement capacity, on the episode's own ``ag``
    (one ``Stepper2D`` run each; cached by ``ag``)."""

    def __init__(self, core: Env2DCore) -> None:
        self.core = core
        mp = core.maps
        self.cap_iso = np.ones(core.q)
        self.cap_iso[list(mp.devices)] = 0.0
        self.cap_hinged = np.ones(core.q)
        m = core.config.model
        e = m.x.friction[m.x.device_index]
        self.device_can_carry = e.normal_load * max(e.mu_max, e.mu_min) > 0.0
        self._cache: OrderedDict[tuple[int, bytes], np.ndarray] = OrderedDict()

    def run(self, ag: np.ndarray, cap: np.ndarray) -> np.ndarray:
        """``M`` (3,) of the run from rest on ``ag`` (n + 1, 2) with the constant multipliers ``cap``."""
        core = self.core
        n = ag.shape[0] - 1
        st = core.ref_stepper
        st.reset(tuple(ag[0]))
        st.advance(np.ascontiguousarray(ag[1:]), np.ascontiguousarray(np.broadcast_to(cap, (n, core.q))))
        S = core.pack(st.Z[:n], st.F[:n], ag[1:], np.empty((n, core.n_s)))
        pk = core.quantities(S).max(axis=0, keepdims=True)
        if not np.all(np.isfinite(pk)):
            raise ValueError("the reference run left the state's range: the ground acceleration is out of range")
        return core.criterion_peaks(pk)[0]

    def inverse(self, ag: np.ndarray, name: str = "") -> np.ndarray:
        """``[1 / VP_iso, 1 / DBR_iso, 1 / FDR_hinged]`` (0 for a zero reference; the criterion's
        ``reward_inverses``, which refuses a zero hinged force on a record that moves the bridge)."""
        key = (ag.shape[0], ag.tobytes())
        if key not in self._cache:
            iso, hinged = self.run(ag, self.cap_iso), self.run(ag, self.cap_hinged)
            self._cache[key] = reward_inverses(iso, hinged, device_can_carry=self.device_can_carry, name=name)
            while len(self._cache) > CACHE_SIZE:
                self._cache.popitem(last=False)
        self._cache.move_to_end(key)
        return self._cache[key]

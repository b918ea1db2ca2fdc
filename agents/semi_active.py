"""Classical semi-active controllers from the literature, for the abutment device and the bearings.

All device laws use the device's relative displacement ``u`` and velocity ``v``: on the default
rigid abutment these are the deck end's displacement and velocity relative to the ground (the
``deck_disp`` and ``deck_vel`` observation entries). A flexible abutment
(``abutment_stiffness_ratio``) would need the abutment node's motion, which is not observed.
A command is a normalised level ``s`` in [0, 1] of the device capacity (2 W = 15.4 MN): the
slip force. A slip-force device is dissipative by construction: while it slides its force
opposes ``v``; while it sticks it holds any force up to ``s`` x capacity.

Dead band: a velocity smaller than ``v_eps`` (default 1 mm/s) counts as zero: the device is
stuck there (the env holds a stuck element at zero velocity at the step ends).

References
----------
McClamroch, N.H. & Gavin, H.P. (1995). Closed loop structural control using electrorheological
dampers. Proc. American Control Conference, 4173-4177.
Jansen, L.M. & Dyke, S.J. (2000). Semiactive control strategies for MR dampers: comparative
study. J. Eng. Mech. 126(8):795-803.
Dyke, S.J., Spencer, B.F., Sain, M.K. & Carlson, J.D. (1996). Modeling and control of
magnetorheological dampers for seismic response reduction. Smart Mater. Struct. 5:565-575.
Inaudi, J.A. (1997). Modulated homogeneous friction: a semi-active damping strategy. Earthquake
Eng. Struct. Dyn. 26:361-376.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg

from fpb_env import assemble, paper_bridge
from fpb_env.model import _validate as check

from .base import Controller

V_EPS = 1e-3  # [m/s] velocity dead band
_DEVICE_OBS = ("deck_disp", "deck_vel")


def _check_level(name: str, x: float) -> float:
    return check.number(name, x, low=0.0, high=1.0)  # a bool or a string is refused by name


def _v_eps(x: float) -> float:
    return check.number("v_eps", x, low=0.0)


class LyapunovBangBang(Controller):
    """Bang-bang law of maximum energy dissipation on the device's motion.

    ``s = high`` when ``u v > 0`` (the deck end moves away from its neutral position, so the
    pendulum energy ``k u^2 / 2`` grows and the device dissipates it), ``s = low`` when
    ``u v < 0`` (let the pendulum re-centre the deck); with ``|v| < v_eps`` (stuck) the previous
    command is held, so a device that caught the deck keeps it until the demand exceeds ``high``.
    The decentralised bang-bang / Lyapunov law of McClamroch & Gavin (1995), in the form
    compared by Jansen & Dyke (2000), with ``V = k u^2 / 2`` of the deck end.

    Parameters
    ----------
    high, low : float
        Levels [-] when dissipating / re-centring.
    v_eps : float
        Velocity dead band [m/s].
    """

    drives = ("device",)
    requires = _DEVICE_OBS
    state_fields = {"s": 0.0}

    def __init__(self, env: Any = None, high: float = 0.1, low: float = 0.0,
                 v_eps: float = V_EPS, **layout: Any) -> None:  # fmt: skip
        self.params = {"high": _check_level("high", high), "low": _check_level("low", low),
                       "v_eps": _v_eps(v_eps)}  # fmt: skip
        super().__init__(env, **layout)

    def _levels(self, obs):
        u, v = self.value(obs, "deck_disp"), self.value(obs, "deck_vel")
        p = self.params
        s = self._state["s"]
        moving = np.abs(v) >= p["v_eps"]
        s[:] = np.where(moving, np.where(u * v > 0.0, p["high"], p["low"]), s)
        return {"device": s}


class ClippedOptimal(Controller):
    """Clipped-optimal control (Dyke et al. 1996): an LQR force, clipped to what the device can do.

    **Design model**: the linear model of the device bridge (``StructuralModel`` of the env:
    M, C, K with the pendulum springs W/R; the bearing friction is left out of the design model,
    it is the nonlinearity the clipping and the bearings add), the device force ``f_d`` on the
    deck end as the control input: ``M q'' + C q' + K q = b_d f_d + E ag``. LQR on
    ``J = int z' z + r (f_d / W)^2 dt`` with ``z = [VP_i / (0.1 W); w_disp DB_i / 0.2 m]``
    (the env's reward scales), ``u = -G x`` (``scipy.linalg.solve_continuous_are``).

    **State**: the full state is not observed (deck interior nodes, pier rotations). It is
    reconstructed statically from the observed displacements ``y = H q`` (deck end, DB_i =
    sliding_i + DP_i, DP_i) as ``q = T y``, ``T = K^-1 H' (H K^-1 H')^-1`` (the shape of least
    strain energy through the measured points, Guyan-like), and the velocities likewise from
    the observed velocities. So the law is a static output feedback ``f_c = -G [T y; T y']``;
    no observer, no dynamics.

    **Clipping** (the device can only oppose its velocity): ``mode="continuous"``:
    ``s = min(|f_c| / F_max, level_max)`` if ``f_c v <= 0`` (dissipative; with v = 0 the device
    sticks and holds up to that force), else 0. ``mode="on-off"``, Dyke's rule:
    ``s = level_max`` if ``(f_c - f) f > 0`` else 0, with the measured device force ``f``; a
    free device (f = 0) is judged by the direction it would push as it slips, ``-sign(v)``,
    so it engages when ``f_c`` is dissipative (and stays off at rest).

    Parameters
    ----------
    r : float
        Control weight [-] (on ``(f_d / W)^2``).
    w_disp : float
        Weight of the deck displacement against the pier shear [-].
    mode : {"continuous", "on-off"}
        Clipping rule.
    level_max : float
        Highest level commanded [-].
    model : StructuralModel, optional
        Design model; default the env's, else ``paper_bridge("device", ground_load="complete")``.
    """

    drives = ("device",)
    requires = ("deck_disp", "deck_vel", "device_force")

    def __init__(self, env: Any = None, r: float = 1.0, w_disp: float = 1.0,
                 mode: str = "continuous", level_max: float = 1.0, model: Any = None,
                 v_eps: float = V_EPS, **layout: Any) -> None:  # fmt: skip
        if mode not in ("continuous", "on-off"):
            raise ValueError(f"mode must be 'continuous' or 'on-off', got {mode!r}")
        self.params = {"r": check.positive("r", r), "w_disp": check.number("w_disp", w_disp), "mode": mode,
                       "level_max": _check_level("level_max", level_max), "v_eps": _v_eps(v_eps)}
        super().__init__(env, **layout)
        if model is None:
            model = env.unwrapped.model if env is not None else assemble(
                paper_bridge("device", ground_load="complete"))  # fmt: skip
        self._design(model)

    def _design(self, m) -> None:
        if m.device_index is None:
            raise ValueError("ClippedOptimal needs a bridge with an abutment device")
        n_p = sum(1 for lab in m.output_labels if lab.startswith("DP"))
        W = sum(e.normal_load for e in m.friction if e.kind == "bearing")
        self.f_max = m.friction[m.device_index].normal_load  # [N] the device capacity
        M, C, K = m.mass, m.damping, m.stiffness
        n = m.n_dof
        b = m.friction_location[:, m.device_index]
        A = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])  # fmt: skip
        B = np.concatenate([np.zeros(n), np.linalg.solve(M, b)])[:, None]
        row = m.output_row
        Cz = np.array([row(f"VP{i + 1}") / (0.1 * W) for i in range(n_p)]
                      + [self.params["w_disp"] * row(f"DB{i + 1}") / 0.2 for i in range(n_p)])
        Q = np.zeros((2 * n, 2 * n))
        Q[:n, :n] = Cz.T @ Cz
        R = np.array([[self.params["r"] / W**2]])
        P = scipy.linalg.solve_continuous_are(A, B, Q, R)
        G = np.linalg.solve(R, B.T @ P)[0]  # f_c = -G x
        # static reconstruction of q from the measured displacements
        H = np.array([row("deck_end_left")] + [row(f"DB{i + 1}") for i in range(n_p)]
                     + [row(f"DP{i + 1}") for i in range(n_p)])  # fmt: skip
        KiH = np.linalg.solve(K, H.T)
        T = KiH @ np.linalg.inv(H @ KiH)
        need = [f"{k}{i + 1}_{e}" for i in range(n_p)
                for k, e in (("bearing", "sliding"), ("pier", "disp"), ("bearing", "velocity"),
                             ("pier", "vel"))]  # fmt: skip
        missing = [nm for nm in need if not self.has(nm)]
        if missing:
            raise ValueError(f"ClippedOptimal needs observation entries {missing}")
        self.lqr_gain = G  # [N per unit state], f_c = -G [q; q_dot]
        # f_c is linear in the observation: one weight per entry (y = [deck, DB_i, DP_i] with
        # DB_i = sliding_i + DP_i, likewise for the velocities)
        gd, gv = G[:n] @ T, G[n:] @ T
        coef: dict[str, float] = {"deck_disp": gd[0], "deck_vel": gv[0]}
        for i in range(n_p):
            b, p = f"bearing{i + 1}", f"pier{i + 1}"
            coef[f"{b}_sliding"] = gd[1 + i]
            coef[f"{p}_disp"] = gd[1 + i] + gd[1 + n_p + i]
            coef[f"{b}_velocity"] = gv[1 + i]
            coef[f"{p}_vel"] = gv[1 + i] + gv[1 + n_p + i]
        w = np.zeros(self.n_obs)
        for nm, c in coef.items():
            w[self._col[nm]] -= c * self._scale[nm]
        self._w_obs = w  # f_c = obs @ w_obs [N]

    def desired_force(self, obs: np.ndarray) -> np.ndarray:
        """The LQR force ``f_c`` [N] on the deck for each row of ``obs`` ``(n, n_obs)``."""
        return obs @ self._w_obs

    def _levels(self, obs):
        p = self.params
        fc = self.desired_force(obs)
        v = self.value(obs, "deck_vel")
        v = np.where(np.abs(v) < p["v_eps"], 0.0, v)
        if p["mode"] == "continuous":
            s = np.where(fc * v <= 0.0, np.minimum(np.abs(fc) / self.f_max, p["level_max"]), 0.0)
        else:
            f = self.value(obs, "device_force")
            free = np.abs(f) < 1e-6 * self.f_max
            f_eff = np.where(free, -np.sign(v), f)  # the direction a slipping device pushes
            s = np.where((fc - f_eff) * f_eff > 0.0, p["level_max"], 0.0)
            s = np.where(free & (v == 0.0), 0.0, s)
        return {"device": s}


class ModulatedFriction(Controller):
    """Modulated homogeneous friction (Inaudi 1997): slip force proportional to the last peak.

    ``s = gain x |u|_peak``, clipped to [0, 1], where ``|u|_peak`` is the largest ``|u|`` of the
    last completed half cycle (between two reversals of ``v``; ``|v| < v_eps`` does not count
    as a reversal), i.e. the deformation at the most recent extremum. The hysteresis loop is
    then homogeneous in the amplitude: a friction damper that scales with the response.
    The slip force per unit peak is ``gain x 15.4 MN`` per metre (gain 0.64 /m equals the
    pendulum stiffness of the paper's deck, W/R = 9.9 MN/m).

    Parameters
    ----------
    gain : float
        Level per metre of peak deformation [1/m].
    """

    drives = ("device",)
    requires = _DEVICE_OBS
    state_fields = {"sign": 0.0, "peak_cur": 0.0, "peak_prev": 0.0}

    def __init__(self, env: Any = None, gain: float = 1.0, v_eps: float = V_EPS,
                 **layout: Any) -> None:  # fmt: skip
        self.params = {"gain": check.number("gain", gain, low=0.0), "v_eps": _v_eps(v_eps)}
        super().__init__(env, **layout)

    def _levels(self, obs):
        u, v = np.abs(self.value(obs, "deck_disp")), self.value(obs, "deck_vel")
        st = self._state
        sgn = np.where(np.abs(v) >= self.params["v_eps"], np.sign(v), 0.0)
        flip = (sgn != 0.0) & (st["sign"] != 0.0) & (sgn != st["sign"])
        st["peak_prev"][:] = np.where(flip, st["peak_cur"], st["peak_prev"])
        st["peak_cur"][:] = np.where(flip, u, np.maximum(st["peak_cur"], u))
        st["sign"][:] = np.where(sgn != 0.0, sgn, st["sign"])
        return {"device": np.clip(self.params["gain"] * st["peak_prev"], 0.0, 1.0)}


class DisplacementTrigger(Controller):
    """A displacement-triggered constraint: engage past ``d_on``, release within ``d_off``.

    ``s = high`` from when ``|u| > d_on`` until ``|u| < d_off`` (``d_off = release x d_on``),
    ``low`` otherwise. Note: a device engaged at a level that holds the deck keeps it where it
    caught it (the deck cannot re-centre while stuck); it re-centres only once the pendulum
    force and the inertia exceed ``high``, so ``high`` sets how firmly it holds.

    Parameters
    ----------
    d_on : float
        Engagement threshold on the deck-end displacement [m].
    release : float
        ``d_off / d_on`` [-], in [0, 1).
    high, low : float
        Levels [-] engaged / released.
    """

    drives = ("device",)
    requires = ("deck_disp",)
    state_fields = {"on": 0.0}

    def __init__(self, env: Any = None, d_on: float = 0.05, release: float = 0.5,
                 high: float = 0.2, low: float = 0.0, **layout: Any) -> None:  # fmt: skip
        self.params = {"d_on": check.positive("d_on", d_on),
                       "release": check.number("release", release, low=0.0, high=1.0, high_open=True),
                       "high": _check_level("high", high), "low": _check_level("low", low)}
        super().__init__(env, **layout)

    def _levels(self, obs):
        u = np.abs(self.value(obs, "deck_disp"))
        p = self.params
        on = self._state["on"]
        on[:] = np.where(u > p["d_on"], 1.0, np.where(u < p["release"] * p["d_on"], 0.0, on))
        return {"device": np.where(on > 0.0, p["high"], p["low"])}


class FrictionBangBang(Controller):
    """Bang-bang bearing friction (``FPBBridgeFriction-v0``): high while the bearings slide away.

    ``s = high`` when ``sum_b u_b v_b > 0`` (the bearings move away from their centres, the
    friction dissipates the energy that the pendulum would store), ``low`` when they return
    (less friction: better re-centring, lower residual displacement). All bearings stuck: the
    previous command is held. With ``per_bearing`` envs, each bearing on its own ``u_b v_b``.
    The bearing analogue of :class:`LyapunovBangBang`.

    Parameters
    ----------
    high, low : float
        Levels [-] of the friction multiplier range.
    """

    drives = ("friction",)
    state_fields = {"s": 0.0}

    def __init__(self, env: Any = None, high: float = 1.0, low: float = 0.0,
                 v_eps: float = V_EPS, **layout: Any) -> None:  # fmt: skip
        self.params = {"high": _check_level("high", high), "low": _check_level("low", low),
                       "v_eps": _v_eps(v_eps)}  # fmt: skip
        super().__init__(env, **layout)
        self._u = self.labels_like("bearing", "_sliding")
        self._v = self.labels_like("bearing", "_velocity")
        if not self._u or len(self._u) != len(self._v):
            raise ValueError("FrictionBangBang needs bearing<k>_sliding and _velocity entries")
        self._per = len(self.layout["friction"]) > 1
        if self._per:
            self.state_fields = {f"s{b}": 0.0 for b in range(len(self._u))}

    def _levels(self, obs):
        p = self.params
        u = np.stack([self.value(obs, nm) for nm in self._u], axis=1)
        v = np.stack([self.value(obs, nm) for nm in self._v], axis=1)
        v = np.where(np.abs(v) < p["v_eps"], 0.0, v)
        if not self._per:
            pw, moving = (u * v).sum(axis=1)[:, None], (v != 0.0).any(axis=1)[:, None]
        else:
            pw, moving = u * v, v != 0.0
        keys = ["s"] if not self._per else [f"s{b}" for b in range(u.shape[1])]
        s = np.stack([self._state[k] for k in keys], axis=1)
        s = np.where(moving, np.where(pw > 0.0, p["high"], p["low"]), s)
        for b, k in enumerate(keys):
            self._state[k][:] = s[:, b]
        return {"friction": s}

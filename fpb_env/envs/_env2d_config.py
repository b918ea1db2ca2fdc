"""Configuration of the bidirectional bridge env: the checked arguments, the bridge, the control
map and the observation and peak maps (shared by ``FPBBridge2DEnv`` and its vector env).

Every observed quantity but the stick flags, the previous action, the running peaks and the
applied levels is one row of a linear map of the packed state
``s = [z_x; z_y; f; ag_x; ag_y]`` (``z_x = [q_x; q_dot_x]`` of the longitudinal model ``.x``,
``z_y`` of the transverse model ``.y``, both physical; ``f`` the friction forces, x elements
first), composed with the stepper's map from its own coordinates (``own_rows``), so the rows
act on ``[z; f; ag]`` of ``Stepper2D`` directly. The peak map ``P`` gives, per row, the signed
quantities of the criterion: the pier base shears ``VP`` in x and y, the bearing slidings in x
and y and the device forces in x and y.
Units: SI (N, m, m/s, m/s^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model import _validate as check
from ..model._validate import show
from ..motion.pairs import GroundMotionPair
from ..units import STANDARD_GRAVITY
from ._config import PIER_DISP_SCALE, PIER_VEL_SCALE, SLIDING_SCALE, VELOCITY_SCALE
from ._env2d_motion import build_pairs

ACTIONS = ("devices", "devices+friction")
#: observation entry kinds besides the linear rows
LIN, STUCK, ACT, PEAK, LEVEL = range(5)


@dataclass(frozen=True, eq=False)
class Env2DConfig:
    """The env's keyword arguments, checked and resolved (see ``FPBBridge2DEnv`` for each)."""

    action: str
    pga_range_g: tuple[float, float] | None
    incidence_deg: float | None  # [deg]; None: drawn per episode
    synthetic_duration: float  # [s]
    synthetic_site: str
    tail_duration: float  # [s]
    control_dt: float  # [s]
    dt: float  # [s]
    substeps: int
    friction_multiplier_range: tuple[float, float]
    actuator_tau: float  # [s]
    scales: tuple[float, float, float]  # shear [N], disp [m], force [N]
    displacement_capacity: float  # [m]
    termination_penalty: float
    model: Any  # BiaxialModel
    pairs: tuple[GroundMotionPair, ...] | None  # None: the synthetic generator
    weight: float  # total bearing normal load W [N]

    @classmethod
    def resolve(cls, action: str = "devices", bridge: Any = None, ground_motions: Any = "synthetic",
                pga_range_g: tuple[float, float] | None = (0.1, 0.8), incidence_deg: float | None = None,
                synthetic_duration: float = 20.0, synthetic_site: str = "firm", tail_duration: float = 10.0,
                control_dt: float = 0.02, dt: float = 0.005,
                friction_multiplier_range: tuple[float, float] = (0.5, 4.0), actuator_tau: float = 0.02,
                shear_scale: float | None = None, disp_scale: float = 0.2, force_scale: float | None = None,
                displacement_capacity: float = 0.6, termination_penalty: float = 1000.0) -> Env2DConfig:  # fmt: skip
        """Check and resolve the keyword arguments (the defaults are the env's)."""
        action = check.choice("action", action, ACTIONS)
        dt = check.positive("dt", dt)
        control_dt = check.positive("control_dt", control_dt)
        sub = round(control_dt / dt)
        if sub < 1 or abs(sub * dt - control_dt) > 1e-9 * control_dt:
            raise ValueError(f"control_dt={show(control_dt)} s must be an integer multiple of dt={show(dt)} s")
        c_range = check.number_pair("friction_multiplier_range", friction_multiplier_range)
        pga = None if pga_range_g is None else check.number_pair("pga_range_g", pga_range_g)
        if pga is not None and pga[0] <= 0.0:
            raise ValueError(f"pga_range_g must be positive, got {show(pga_range_g)}")
        theta = None if incidence_deg is None else check.number("incidence_deg", incidence_deg)
        syn = check.positive("synthetic_duration", synthetic_duration)
        if syn < control_dt:
            raise ValueError(f"synthetic_duration = {show(syn)} s is shorter than one control step "
                             f"(control_dt = {show(control_dt)} s)")  # fmt: skip
        from ..motion.synthetic import SITE_PRESETS

        site = check.choice("synthetic_site", synthetic_site, tuple(sorted(SITE_PRESETS)))
        tail = check.non_negative("tail_duration", tail_duration)
        tau = check.non_negative("actuator_tau", actuator_tau)
        capacity = check.positive("displacement_capacity", displacement_capacity, allow_inf=True)
        penalty = check.non_negative("termination_penalty", termination_penalty)
        shear_s = None if shear_scale is None else check.positive("shear_scale", shear_scale)
        disp_s = check.positive("disp_scale", disp_scale)
        force_s = None if force_scale is None else check.positive("force_scale", force_scale)
        model = build_model2d(bridge)
        mu_max = max(e.mu_max for e in model.x.friction if e.kind == "bearing")
        if action == "devices+friction" and not mu_max * c_range[1] < 1.0:
            raise ValueError(f"friction_multiplier_range={show(friction_multiplier_range)} drives the friction "
                             f"coefficient to mu_max x high = {mu_max * c_range[1]:.4g} >= 1; the upper "
                             f"multiplier must be below {1.0 / mu_max:.4g}")  # fmt: skip
        w_total = sum(e.normal_load for e in model.x.friction if e.kind == "bearing")
        scales = (0.1 * w_total if shear_s is None else shear_s, disp_s, w_total if force_s is None else force_s)
        pairs = build_pairs(ground_motions, control_dt)
        return cls(action=action, pga_range_g=pga, incidence_deg=theta, synthetic_duration=syn,
                   synthetic_site=site, tail_duration=tail, control_dt=control_dt, dt=dt, substeps=int(sub),
                   friction_multiplier_range=c_range, actuator_tau=tau, scales=scales,
                   displacement_capacity=capacity, termination_penalty=penalty, model=model, pairs=pairs,
                   weight=float(w_total))  # fmt: skip


def build_model2d(bridge: Any):
    """The ``BiaxialModel`` of ``bridge``: None (``biaxial_paper_bridge("device")``), a
    configuration name, a dict of ``biaxial_paper_bridge`` overrides (with an optional
    ``"configuration"``), a ``BiaxialBridgeSpec`` or a ``BiaxialModel``. Names and dicts take
    ``ground_load="complete"`` unless they say otherwise, as the 1-D envs' (with it a device at
    level 1 is the hinged bridge). It must have a device at the left abutment in both directions
    and friction pendulum bearings."""
    from ..biaxial import BiaxialBridgeSpec, BiaxialModel, assemble_biaxial, biaxial_paper_bridge

    try:
        if bridge is None or isinstance(bridge, str):
            model = assemble_biaxial(biaxial_paper_bridge(bridge or "device", ground_load="complete"))
        elif isinstance(bridge, dict):
            kw = {"ground_load": "complete", **bridge}
            model = assemble_biaxial(biaxial_paper_bridge(kw.pop("configuration", "device"), **kw))
        elif isinstance(bridge, BiaxialBridgeSpec):
            model = assemble_biaxial(bridge)
        elif isinstance(bridge, BiaxialModel):
            model = bridge
        else:
            raise TypeError("bridge must be a BiaxialBridgeSpec, a BiaxialModel, a configuration name, a dict "
                            f"or None, got {show(bridge)}")  # fmt: skip
    except (ValueError, TypeError) as exc:  # name the argument
        msg = str(exc)
        raise type(exc)(msg if msg.startswith("bridge") else f"bridge: {msg}") from exc
    for d, m in (("longitudinal", model.x), ("transverse", model.y)):
        if m.device_index is None:
            raise ValueError(f"bridge: the env needs a slip-force device at the left abutment in both directions; "
                             f"the {d} direction has none (use the 'device' configuration)")  # fmt: skip
    if not model.pairs:
        raise ValueError("bridge: the env needs friction pendulum bearings (the bridge has none)")
    if any(e.kind == "hinge" for e in model.friction):  # the 2-D env is not checked with hinges
        raise ValueError("bridge: the 2-D env has no pier hinges in this version (pier_hinges given)")
    return model


@dataclass(frozen=True, eq=False)
class Maps:
    """The control map and the observation and peak maps of a configuration.

    ``ctrl`` (q,) action entry driving each friction element (-1: none), ``lo``, ``hi`` its
    multiplier at level 0 and 1; ``level0`` (n_act,) starting levels and ``a0`` their actions;
    ``L`` (n_lin, n_s) the linear observation rows (on the stepper's own packed state
    ``[z; f; ag]``); ``kind``, ``index``, ``inv_scale`` the observation entries; ``P`` (n_p,
    n_s) the peak rows (VP x, VP y by pier, sliding x, y by bearing, device force x, y)."""

    ctrl: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n_act: int
    level0: np.ndarray
    a0: np.ndarray
    L: np.ndarray
    kind: np.ndarray
    index: np.ndarray
    inv_scale: np.ndarray
    labels: tuple[str, ...]
    scales: dict[str, float]
    P: np.ndarray
    n_piers: int
    n_bearings: int
    devices: tuple[int, int]


def own_rows(R: np.ndarray, layout: Any, nx2: int, ny2: int) -> np.ndarray:
    """Rows ``R`` on the physical packing ``[z_x; z_y; f; ag]`` as rows on the stepper's own
    ``[z; f; ag]`` (``Stepper2D.layout``: ``z_x = T_x z[ix]``, ``z_y = T_y z[iy]``), so that
    the fronts read the stepper's states without converting them."""
    n2 = 2 * layout.n
    out = np.zeros((R.shape[0], n2 + R.shape[1] - nx2 - ny2))
    for idx, s, cols in ((layout.ix, layout.sx, slice(0, nx2)), (layout.iy, layout.sy, slice(nx2, nx2 + ny2))):
        T = s.to_physical
        out[:, idx] = R[:, cols] if T is None else R[:, cols] @ T
    out[:, n2:] = R[:, nx2 + ny2 :]
    return np.ascontiguousarray(out)


def build_maps(c: Env2DConfig, layout: Any) -> Maps:
    """The maps of a resolved configuration (see :class:`Maps`) on the packed states of the
    stepper ``layout`` (``own_rows``)."""
    m = c.model
    mx, my = m.x, m.y
    nx, ny = mx.n_dof, my.n_dof
    qx = mx.n_friction
    q = qx + my.n_friction
    ns = 2 * nx + 2 * ny + q + 2
    offs = {"x": (0, nx, 0), "y": (2 * nx, ny, qx)}  # state offset, n_dof, friction offset
    dirs = (("x", mx), ("y", my))

    def row(d, q_vec=None, v_vec=None, f_col=None, ag=False):
        r = np.zeros(ns)
        o, n, fo = offs[d]
        if q_vec is not None:
            r[o : o + n] = q_vec
        if v_vec is not None:
            r[o + n : o + 2 * n] = v_vec
        if f_col is not None:
            r[2 * nx + 2 * ny + fo + f_col] = 1.0
        if ag:
            r[ns - 2 + (d == "y")] = 1.0
        return r

    def out(mod, label):
        return mod.outputs[list(mod.output_labels).index(label)]

    # control: the two devices, then (devices+friction) every bearing element of both directions
    dev = (mx.device_index, qx + my.device_index)
    ctrl = np.full(q, -1, dtype=np.int64)
    lo, hi = np.ones(q), np.ones(q)
    for k, j in enumerate(dev):
        ctrl[j], lo[j], hi[j] = k, 0.0, 1.0
    n_act = 2
    if c.action == "devices+friction":
        for ix, iy in m.pairs:
            for j in (ix, qx + iy):
                ctrl[j] = 2
                lo[j], hi[j] = c.friction_multiplier_range
        n_act = 3
    level0 = np.zeros(n_act)
    if n_act == 3:  # the bearings start at multiplier 1 (clipped into the range)
        c_lo, c_hi = c.friction_multiplier_range
        level0[2] = min(1.0, max(0.0, (1.0 - c_lo) / (c_hi - c_lo))) if c_hi > c_lo else 0.0
    a0 = 2.0 * level0 - 1.0

    rows, kind, index, scale, labels = [], [], [], [], []

    def add(k, i, s, name):
        kind.append(k)
        index.append(i)
        scale.append(s)
        labels.append(name)

    def lin(r, s, name):
        rows.append(r)
        add(LIN, len(rows) - 1, s, name)

    shear_s, disp_s, force_s = c.scales
    for b, (ix, iy) in enumerate(m.pairs):
        pre = f"bearing{b + 1}"
        for d, mod in dirs:
            j = ix if d == "x" else iy
            lin(row(d, q_vec=mod.friction_location[:, j]), SLIDING_SCALE, f"{pre}_sliding_{d}")
        for d, mod in dirs:
            j = ix if d == "x" else iy
            lin(row(d, v_vec=mod.friction_location[:, j]), VELOCITY_SCALE, f"{pre}_velocity_{d}")
        for d, mod in dirs:
            j = ix if d == "x" else iy
            e = mod.friction[j]
            lin(row(d, f_col=j), e.mu_max * e.normal_load, f"{pre}_force_{d}")
        add(STUCK, ix, 1.0, f"{pre}_stuck")
    n_piers = mx.spec.n_piers
    for i in range(n_piers):
        for d, mod in dirs:
            lin(row(d, q_vec=out(mod, f"DP{i + 1}")), PIER_DISP_SCALE, f"pier{i + 1}_disp_{d}")
        for d, mod in dirs:
            lin(row(d, v_vec=out(mod, f"DP{i + 1}")), PIER_VEL_SCALE, f"pier{i + 1}_vel_{d}")
        for d, mod in dirs:
            lin(row(d, q_vec=out(mod, f"VP{i + 1}")), shear_s, f"pier{i + 1}_shear_{d}")
    for d, mod in dirs:
        lin(row(d, q_vec=out(mod, "deck_end_left")), SLIDING_SCALE, f"deck_disp_{d}")
    for d, mod in dirs:
        lin(row(d, v_vec=out(mod, "deck_end_left")), VELOCITY_SCALE, f"deck_vel_{d}")
    for d, mod in dirs:
        lin(row(d, f_col=mod.device_index), force_s, f"device_force_{d}")
    for d, _ in dirs:
        lin(row(d, ag=True), STANDARD_GRAVITY, f"ground_acc_{d}")
    for k in range(n_act):
        add(ACT, k, 1.0, f"prev_action{k}")
    for k, (name, s) in enumerate((("peak_pier_shear", shear_s), ("peak_bearing_disp", disp_s),
                                   ("peak_device_force", force_s))):  # fmt: skip
        add(PEAK, k, s, name)
    if c.actuator_tau > 0.0:
        for k in range(n_act):
            add(LEVEL, k, 1.0, f"applied_level{k}")

    P = [row(d, q_vec=out(mod, f"VP{i + 1}")) for d, mod in dirs for i in range(n_piers)]
    P += [row(d, q_vec=mod.friction_location[:, ix if d == "x" else iy]) for d, mod in dirs
          for ix, iy in m.pairs]  # fmt: skip
    P += [row(d, f_col=mod.device_index) for d, mod in dirs]
    return Maps(ctrl=ctrl, lo=lo, hi=hi, n_act=n_act, level0=level0, a0=a0,
                L=own_rows(np.array(rows), layout, 2 * nx, 2 * ny), kind=np.array(kind, dtype=np.int64),
                index=np.array(index, dtype=np.int64), inv_scale=1.0 / np.array(scale),
                labels=tuple(labels), scales=dict(zip(labels, scale, strict=True)),
                P=own_rows(np.array(P), layout, 2 * nx, 2 * ny), n_piers=n_piers, n_bearings=len(m.pairs),
                devices=(int(dev[0]), int(dev[1])))  # fmt: skip


def check_options(options: Any) -> dict[str, Any]:
    """``reset`` options as a dict: ``ground_motion`` (a record name or a pair), ``pga_g`` (a
    positive float or None: unscaled), ``incidence_deg`` (a finite angle or None: drawn);
    others raise ``ValueError``."""
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict or None, got {show(options)}")
    unknown = set(options) - {"ground_motion", "pga_g", "incidence_deg"}
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: "
                         "['ground_motion', 'incidence_deg', 'pga_g']")  # fmt: skip
    if options.get("pga_g") is not None:
        check.positive("options['pga_g']", options["pga_g"])
    if options.get("incidence_deg") is not None:
        check.number("options['incidence_deg']", options["incidence_deg"])
    return options


def episode_steps(duration: float, tail: float, control_dt: float) -> int:
    """Control steps of an episode: the record plus the tail, at least one."""
    return max(1, math.ceil((duration + tail) / control_dt - 1e-9))

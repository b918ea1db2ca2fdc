"""Configuration of the bridge envs: argument checks, bridge and ground-motion resolution, the
control map, the observation program, reset options and the episode peaks.

Shared by :class:`fpb_env.envs.FPBBridgeEnv` and
:class:`fpb_env.envs.vector_env.FPBBridgeVectorEnv`, so that both resolve their keyword
arguments, draw their ground motions and report their peaks by the same code. Units: SI; the
peaks are reported in kN, kN-m and cm (``SimulationResult.peaks``).

The observation program is a list of entries ``(kind, index, 1 / scale)``: kind ``_K_LIN`` is
row ``index`` of the linear map ``lin @ [z; f; ag]`` (physical ``z = [q; q_dot]``), the others
read a friction element's sliding velocity, force ratio, stick flag or force, the ground
acceleration, or a previous action entry.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..model.assembly import StructuralModel, assemble
from ..model.bridge import BridgeSpec
from ..model.presets import paper_bridge
from ..motion.ground_motion import GroundMotion
from ..units import CM, KN, STANDARD_GRAVITY

CONTROLS = ("abutment", "friction", "both")
OBSERVATIONS = ("full", "sensors")
SLIDING_SCALE = 0.6  # [m] bearing sliding and deck displacement (the displacement capacity)
VELOCITY_SCALE = 1.0  # [m/s] bearing sliding and deck velocity
PIER_DISP_SCALE = 0.02  # [m] pier-top displacement
PIER_VEL_SCALE = 0.2  # [m/s] pier-top velocity
_K_LIN, _K_VEL, _K_RATIO, _K_STUCK, _K_FORCE, _K_AG, _K_ACT = range(7)
_FEMA = {"fema-farfield": "farfield", "fema-nearfield": "nearfield"}
_OPTIONS = frozenset({"ground_motion", "pga_g"})


def _range(name: str, value: Any, low: float = 0.0) -> tuple[float, float]:
    try:
        a, b = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (low, high), got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)) or a < low or b < a:
        raise ValueError(f"{name} must be finite with {low} <= low <= high, got {value!r}")
    return a, b


def _nonneg(name: str, value: Any, *, positive: bool = False, allow_inf: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    bad = math.isnan(x) or (math.isinf(x) and not allow_inf) or x < 0.0 or (positive and x == 0.0)
    if bad:
        need = "positive" if positive else "non-negative"
        raise ValueError(
            f"{name} must be {need}{'' if allow_inf else ' and finite'}, got {value!r}"
        )
    return x


def _collect_warnings(func, *args) -> list[str]:
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        func(*args)
    return [str(w.message) for w in caught]


def build_model(control: str, bridge: Any) -> StructuralModel:
    """Assemble the bridge of ``bridge`` (spec, configuration name, overrides dict or None)."""
    default = "isolated" if control == "friction" else "device"
    if bridge is None:
        spec = paper_bridge(default, ground_load="complete")
    elif isinstance(bridge, BridgeSpec):
        spec = bridge
    elif isinstance(bridge, str):
        spec = paper_bridge(bridge, ground_load="complete")
    elif isinstance(bridge, dict):
        kw = {"ground_load": "complete", **bridge}
        spec = paper_bridge(kw.pop("configuration", default), **kw)
    else:
        raise TypeError(
            f"bridge must be a BridgeSpec, a configuration name, a dict or None, got {bridge!r}"
        )
    model = assemble(spec)
    if control in ("abutment", "both") and model.device_index is None:
        raise ValueError(f"control={control!r} needs a bridge with an abutment device ('device')")
    if control in ("friction", "both") and not any(e.kind == "bearing" for e in model.friction):
        raise ValueError(f"control={control!r} needs a bridge with friction pendulum bearings")
    return model


def build_suite(source: Any):
    """The ground-motion suite of ``ground_motions`` (None for the synthetic generator)."""
    from ..motion.suites import GroundMotionSuite, load_fema_p695, load_folder

    if isinstance(source, str) and source == "synthetic":
        return None
    if isinstance(source, str) and source in _FEMA:
        return load_fema_p695(_FEMA[source])
    if isinstance(source, GroundMotionSuite):
        return source
    if isinstance(source, GroundMotion):
        return GroundMotionSuite((source,), source.name)
    if isinstance(source, (str, Path)):
        path = Path(source)
        if path.is_dir():
            return load_folder(path)
        if path.is_file():
            from ..motion.records import load_record

            return GroundMotionSuite((load_record(path),), path.stem)
        raise ValueError(
            f"ground_motions={source!r} is neither 'synthetic', one of {sorted(_FEMA)}, "
            "nor an existing path"
        )
    if isinstance(source, (list, tuple)):
        return GroundMotionSuite(tuple(source), "custom")
    raise TypeError(
        "ground_motions must be a str, a GroundMotion, a list or a GroundMotionSuite, "
        f"got {source!r}"
    )


def control_map(model: StructuralModel, control: str, per_bearing: bool,
                c_range: tuple[float, float]) -> SimpleNamespace:  # fmt: skip
    """Which action entry drives each friction element (``ctrl``, -1: none), the multiplier
    range ``lo``, ``hi`` of each, and the starting levels ``level0`` and actions ``a0``."""
    q = model.n_friction
    bearings = [j for j in model.bearing_of_pier if j is not None]
    ctrl = np.full(q, -1, dtype=np.int64)
    lo, hi = np.ones(q), np.ones(q)  # uncontrolled: fixed multiplier lo (= 1)
    n_act = 0
    if control in ("abutment", "both"):
        ctrl[model.device_index] = 0
        lo[model.device_index], hi[model.device_index] = 0.0, 1.0
        n_act = 1
    if control in ("friction", "both"):
        for b, j in enumerate(bearings):
            ctrl[j] = n_act + (b if per_bearing else 0)
            lo[j], hi[j] = c_range
        n_act += len(bearings) if per_bearing else 1
    s0 = np.zeros(q)
    a0 = np.zeros(n_act)
    for j in range(q):
        if ctrl[j] >= 0 and model.friction[j].kind == "bearing":
            width = hi[j] - lo[j]
            s0[j] = min(1.0, max(0.0, (1.0 - lo[j]) / width)) if width > 0 else 0.0
        if ctrl[j] >= 0:
            a0[ctrl[j]] = 2.0 * s0[j] - 1.0
    law = np.array([[e.normal_load, e.mu_max, e.mu_min, e.rate] for e in model.friction]).T.copy()
    return SimpleNamespace(bearings=bearings, ctrl=ctrl, lo=lo, hi=hi, n_act=n_act,
                           level0=s0, a0=a0, law=law)  # fmt: skip


def observation_program(model: StructuralModel, bearings: list[int], observation: str,
                        scales: tuple[float, float, float], n_act: int) -> SimpleNamespace:  # fmt: skip
    """The linear map ``lin @ [z; f; ag]`` of every observed quantity and the obs program
    (``okind``, ``oidx``, ``oscale``, ``labels``), plus the output rows ``prow`` of the peaks
    and the integer parameters ``ip = (n_piers, n_abutment_rows, device index or -1)``."""
    m = model
    n, q = m.n_dof, m.n_friction
    ncol = 2 * n + q + 1
    rows: list[np.ndarray] = []

    def disp(o):
        r = np.zeros(ncol)
        r[:n] = o
        return r

    def vel(o):
        r = np.zeros(ncol)
        r[n : 2 * n] = o
        return r

    Minv = np.linalg.inv(m.mass)
    G = Minv @ np.hstack([-m.stiffness, -m.damping, m.friction_location, m.ground_load[:, None]])

    def acc(o):  # absolute acceleration of the output o @ q
        r = o @ G
        r[-1] += o @ m.influence
        return r

    out = {lab: m.outputs[i] for i, lab in enumerate(m.output_labels)}
    labels = m.output_labels
    n_piers = m.spec.n_piers
    B = m.friction_location
    ar = [lab for lab in labels if lab.startswith(("AR_", "deck_end_force_"))]
    prow = np.array(
        [labels.index(f"{key}{i + 1}") for key in ("VP", "MP", "DP", "DB") for i in range(n_piers)]
        + [labels.index(lab) for lab in ar],
        dtype=np.int64,
    )
    dev = -1 if m.device_index is None else m.device_index
    ip = np.array([n_piers, len(ar), dev], dtype=np.int64)

    kind, idx, scale, names = [], [], [], []

    def add(k, i, s, name):
        kind.append(k)
        idx.append(i)
        scale.append(1.0 / s)
        names.append((name, s))

    def lin_row(r, s, name):
        rows.append(r)
        add(_K_LIN, len(rows) - 1, s, name)

    shear_s, _, force_s = scales
    sensors = observation == "sensors"
    for j in bearings:
        b = f"bearing{bearings.index(j) + 1}"
        lin_row(disp(B[:, j]), SLIDING_SCALE, f"{b}_sliding")
        if sensors:
            R = m.spec.bearings[m.bearing_of_pier.index(j)].radius
            r = disp(-(m.friction[j].normal_load / R) * B[:, j])
            r[2 * n + j] = 1.0
            lin_row(r, shear_s, f"{b}_shear")
        else:
            add(_K_VEL, j, VELOCITY_SCALE, f"{b}_velocity")
            add(_K_RATIO, j, 1.0, f"{b}_force_ratio")
            add(_K_STUCK, j, 1.0, f"{b}_stuck")
    for i in range(n_piers):
        o = out[f"DP{i + 1}"]
        p = f"pier{i + 1}"
        lin_row(disp(o), PIER_DISP_SCALE, f"{p}_disp")
        if sensors:
            lin_row(acc(o), STANDARD_GRAVITY, f"{p}_acc")
        else:
            lin_row(vel(o), PIER_VEL_SCALE, f"{p}_vel")
        lin_row(disp(out[f"VP{i + 1}"]), shear_s, f"{p}_shear")
    o = out["deck_end_left"]
    lin_row(disp(o), SLIDING_SCALE, "deck_disp")
    if sensors:
        lin_row(acc(o), STANDARD_GRAVITY, "deck_acc")
    else:
        lin_row(vel(o), VELOCITY_SCALE, "deck_vel")
    if dev >= 0:
        add(_K_FORCE, dev, force_s, "device_force")
    else:
        add(_K_LIN, len(rows), 1.0, "device_force")
        rows.append(np.zeros(ncol))
    add(_K_AG, 0, STANDARD_GRAVITY, "ground_acc")
    n_sensor = len(kind)
    for i in range(n_act):
        add(_K_ACT, i, 1.0, f"prev_action{i}")
    return SimpleNamespace(
        lin=np.ascontiguousarray(np.array(rows).reshape(len(rows), ncol)),
        okind=np.array(kind, dtype=np.int64), oidx=np.array(idx, dtype=np.int64),
        oscale=np.array(scale), names=names, n_sensor=n_sensor, prow=prow, ip=ip,
        outputs=np.ascontiguousarray(m.outputs), n_peak=5 * n_piers + 2,
    )  # fmt: skip


def check_options(options: Any) -> dict[str, Any]:
    """``options`` of ``reset`` as a dict; unknown keys raise ``ValueError``."""
    options = {} if options is None else options
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict or None, got {options!r}")
    unknown = set(options) - _OPTIONS
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {sorted(_OPTIONS)}")
    return options


def pick_motion(rng: np.random.Generator, options: dict[str, Any], suite,
                pga_range: tuple[float, float] | None, syn_duration: float,
                syn_site: str) -> tuple[GroundMotion, int | None]:  # fmt: skip
    """The episode's ground motion (and the synthetic record seed), drawn with ``rng``:
    the PGA first, then the record (or the synthetic record seed)."""
    chosen = options.get("ground_motion")
    if "pga_g" in options:
        pga = options["pga_g"]
        if pga is not None:
            pga = _nonneg("options['pga_g']", pga, positive=True)
    else:
        pga = None if pga_range is None else float(rng.uniform(*pga_range))
    record_seed = None
    if chosen is None:
        if suite is None:
            from ..motion.synthetic import kanai_tajimi

            record_seed = int(rng.integers(0, 2**63 - 1))
            gm = kanai_tajimi(np.random.default_rng(record_seed), 0.4 if pga is None else pga,
                              syn_duration, 0.01, site=syn_site,
                              name=f"synthetic_{syn_site}_{record_seed}")  # fmt: skip
            return gm, record_seed
        gm = suite.sample(rng)
    elif isinstance(chosen, GroundMotion):
        gm = chosen
    elif isinstance(chosen, str):
        names = () if suite is None else suite.names
        if chosen not in names:
            raise ValueError(
                f"unknown record name {chosen!r} in options['ground_motion']; "
                + (
                    f"known: {list(names)}"
                    if names
                    else "the synthetic source has no named records (pass a GroundMotion)"
                )
            )
        gm = suite[chosen]
    else:
        raise ValueError(
            f"options['ground_motion'] must be a record name or a GroundMotion, got {chosen!r}"
        )
    if pga is not None:
        gm = gm.scaled_to_pga(pga)
    return gm, record_seed


def episode_steps(gm: GroundMotion, tail: float, control_dt: float) -> int:
    """Control steps of an episode on ``gm``: the record plus the tail, at least one."""
    return max(1, math.ceil((gm.duration + tail) / control_dt - 1e-9))


def initial_obs(lin: np.ndarray, okind: np.ndarray, oidx: np.ndarray, oscale: np.ndarray,
                a_prev: np.ndarray, ag0: float, out: np.ndarray) -> np.ndarray:  # fmt: skip
    """The observation at rest at t = 0 (z = 0, f = 0, all stuck), by the same program, into
    the float32 array ``out`` (no noise)."""
    # vectorised (a reset per episode of every sub-env): entry by entry the same products
    val = np.where(okind == _K_STUCK, 1.0, 0.0)
    val[okind == _K_AG] = ag0
    lin_rows = okind == _K_LIN
    val[lin_rows] = lin[oidx[lin_rows], -1] * ag0
    act = okind == _K_ACT
    val[act] = a_prev[oidx[act]]
    out[:] = val * oscale
    return out


def peaks_dict(peak: np.ndarray, n_piers: int, has_device: bool) -> dict[str, float]:
    """The episode peaks from the kernel's running maxima, as ``SimulationResult.peaks()``
    (same keys, order and units)."""
    n = n_piers
    pk = peak.tolist()
    out: dict[str, float] = {}
    for blk, (key, unit) in enumerate((("VP", KN), ("MP", KN), ("DP", CM), ("DB", CM))):
        for i in range(n):
            out[f"{key}{i + 1}"] = pk[blk * n + i] / unit
    out["AR"] = pk[5 * n] / KN
    for i in range(n):
        out[f"S{i + 1}"] = pk[4 * n + i] / CM
    if has_device:
        out["FD"] = pk[5 * n + 1] / KN
    return out

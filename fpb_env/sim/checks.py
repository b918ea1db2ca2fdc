"""Sanity checks of a bridge model before it is trusted: a short energy-balance run.

A degenerate spec (micrometre spans, a deck of near-zero density) still assembles and simulates,
but its modes are so stiff or so light that the exact integration loses its digits; the
response is then noise, and only the energy balance shows it (residuals up to 1e7 instead of
1e-8). :func:`check_energy_balance` runs a short harmonic record through the model once, and
warns, naming the spec fields outside their plausible range, if the balance fails. The result is
cached per model object, so repeated ``simulate()`` calls pay nothing after the first.

Units: SI; the residual is relative (``max |E_input - E_stored - E_dissipated| / max E_input``).
"""

from __future__ import annotations

import math
import threading
import warnings
import weakref

import numpy as np

from ..model._validate import show as _show

RESIDUAL_TOLERANCE = 1e-3  # [-] the exact method balances to ~1e-8 on sound models
CHECK_DT = 0.01  # [s]
CHECK_DURATION = 2.0  # [s]
CHECK_AMPLITUDE = 1.0  # [m/s^2]
CHECK_OMEGA = 2.0 * math.pi  # [rad/s] 1 Hz: near the isolated periods of bridges
_results: dict[int, float] = {}  # id(model) -> residual, dropped when the model is collected
_by_spec: dict = {}  # BridgeSpec -> residual: equal specs assemble to equal models
_MAX_SPECS = 256
_state = threading.local()  # .running: the check's own simulate() must not check again


def suspect_fields(spec) -> list[str]:
    """The spec's fields outside :data:`fpb_env.model.bridge.PLAUSIBLE`, as ``"name = value"``."""
    from ..model.bridge import PLAUSIBLE

    if spec is None:
        return []
    out = []

    def test(name, key, value):
        low, high, _ = PLAUSIBLE[key]
        if value is not None and math.isfinite(value) and not low <= value <= high:
            out.append(f"{name} = {_show(value)}")

    for i, x in enumerate(spec.spans):
        test(f"spans[{i}]", "span", x)
    for i, x in enumerate(spec.pier_heights):
        test(f"pier_heights[{i}]", "pier_height", x)
    for part in ("deck", "pier"):
        sec = getattr(spec, part)
        for f in ("area", "inertia", "elastic_modulus", "density"):
            test(f"{part}.{f}", f, getattr(sec, f))
    for i, b in enumerate(spec.bearings):
        test(f"bearings[{i}].radius", "radius", b.radius)
        test(f"bearings[{i}].vertical_load", "vertical_load", b.vertical_load)
    test("weight_ratio", "weight_ratio", spec.weight_ratio)
    test("gravity", "gravity", spec.gravity)
    return out


def check_energy_balance(bridge, *, tolerance: float = RESIDUAL_TOLERANCE, dt: float = CHECK_DT,
                         method: str = "exact") -> float:  # fmt: skip
    """Run a short harmonic record through ``bridge`` and warn if its energy does not balance.

    Parameters
    ----------
    bridge : BridgeSpec or StructuralModel
        The bridge. The result is cached by the spec (equal specs assemble to equal models) and,
        for a model without a spec, by the model object.
    tolerance : float
        Largest acceptable relative residual [-].
    dt : float
        Step of the check run [s].
    method : {"exact", "paper"}
        Shear-balance solver of the check run.

    Returns
    -------
    float
        The relative energy residual of the check run [-] (NaN or inf if it could not be
        computed; both warn).

    Warns
    -----
    UserWarning
        If the residual exceeds ``tolerance`` or is not finite; the message names the spec fields
        outside their plausible range (the likely cause).
    """
    from ..model.assembly import StructuralModel, assemble
    from ..motion.synthetic import harmonic

    spec = bridge.spec if isinstance(bridge, StructuralModel) else bridge
    try:
        spec_key = (spec, tolerance, dt, method) if spec is not None else None
        hash(spec_key)
    except TypeError:
        spec_key = None
    if spec_key is not None and spec_key in _by_spec:
        return _by_spec[spec_key]
    model = bridge if isinstance(bridge, StructuralModel) else assemble(bridge)
    key = id(model)
    if key in _results:
        return _results[key]
    if getattr(_state, "running", False):
        return float("nan")
    from .simulator import simulate

    _state.running = True
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")  # the check's own run says nothing but its verdict
            record = harmonic(CHECK_AMPLITUDE, CHECK_OMEGA, CHECK_DURATION, dt, name="energy check")
            residual = simulate(model, record, dt=dt, method=method).energy_residual
    except (ValueError, FloatingPointError, np.linalg.LinAlgError):
        residual = float("nan")
    finally:
        _state.running = False
    _results[key] = residual
    weakref.finalize(model, _results.pop, key, None)
    if spec_key is not None:
        if len(_by_spec) >= _MAX_SPECS:
            _by_spec.pop(next(iter(_by_spec)))
        _by_spec[spec_key] = residual
    if not residual <= tolerance:
        fields = suspect_fields(model.spec)
        cause = ("suspect parameters: " + ", ".join(fields)) if fields else (
            "no field is outside its plausible range; check the ratios of masses and stiffnesses")
        name = getattr(model.spec, "name", "") or "the bridge"
        warnings.warn(f"{name}: the energy balance of a {CHECK_DURATION:g} s check run fails (relative "
                      f"residual {residual:.3g} > {tolerance:g}); the model is probably degenerate and its "
                      f"response unreliable; {cause}", UserWarning, stacklevel=2)  # fmt: skip
    return residual

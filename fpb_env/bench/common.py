"""Shared helpers of the benchmark sections: timing, the paper's records, peak errors, JSON."""

from __future__ import annotations

import os
import platform
import time
from pathlib import Path

import numpy as np

import fpb_env
from fpb_env import GroundMotion
from fpb_env.motion.records import load_record
from fpb_env.motion.shipped import paper_record_path, paper_records_dir

DEFAULT_RECORDS = paper_records_dir()  # the records shipped with the package
TABLE2_KEYS = ("VP1", "VP2", "MP1", "MP2", "DP1", "DP2", "DB1", "DB2", "AR")
DTS = (0.02, 0.01, 0.005, 0.002, 0.001)
NEWMARK_VARIANTS = (  # (label, regularisation, keyword arguments)
    ("NM-ep 1e-4", "elastoplastic", {"yield_disp": 1e-4}),
    ("NM-ep 1e-5", "elastoplastic", {"yield_disp": 1e-5}),
    ("NM-tanh 1e-3", "tanh", {"v_eps": 1e-3}),
)


def best_of(fn, repeat: int) -> float:
    """Smallest wall time [s] of ``repeat`` calls of ``fn()``."""
    best = np.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def records(quick: bool, folder: Path | None = None) -> dict[str, GroundMotion]:
    """The paper's records as used in Table II (El Centro's 0.02 s samples applied at 0.01 s).

    ``folder``'s files replace the shipped records of the same name (default: the shipped ones).
    """
    kobe = load_record(paper_record_path("kobe", folder))
    out = {"kobe": kobe}
    if not quick:
        ec = load_record(paper_record_path("el_centro", folder))
        out["el_centro_as_paper"] = GroundMotion(ec.acceleration, 0.01, "elcentro_1940_ns@0.01s")
        out["mexico"] = load_record(paper_record_path("mexico", folder))
    return out


def truncate(gm: GroundMotion, duration: float) -> GroundMotion:
    """The first ``duration`` seconds of a record."""
    n = int(round(duration / gm.dt)) + 1
    return GroundMotion(gm.acceleration[:n], gm.dt, f"{gm.name}[0:{duration:g}s]")


def peak_error(pk: dict, ref: dict) -> tuple[float, str]:
    """Max over the Table II keys (nonzero in ``ref``) of |pk/ref - 1|, and the worst key."""
    errs = {k: abs(pk[k] / ref[k] - 1.0) for k in TABLE2_KEYS if ref.get(k, 0.0) > 0.0}
    worst = max(errs, key=errs.get)
    return errs[worst], worst


def jsonable(x):
    """``x`` with numpy values as Python ones and non-finite floats as strings."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.integer | np.bool_):
        return x.item()
    if isinstance(x, float | np.floating):
        x = float(x)
        return x if np.isfinite(x) else str(x)
    return x


def machine_info() -> dict:
    """Platform, versions, thread and core counts and the load average at the start."""
    import numba

    info = {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "numba_threads": numba.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "loadavg_start": list(os.getloadavg()),
        "fpb_env": fpb_env.__version__,
    }
    try:
        from importlib.metadata import version

        info["openseespy"] = version("openseespy")
    except Exception:  # noqa: BLE001
        info["openseespy"] = None
    return info

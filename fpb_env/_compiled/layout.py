"""The records that the compiled kernels take, and the named slots of their outputs.

As MuJoCo passes one constant model and one mutable data record, the kernels take a few named
records instead of dozens of positional arrays: numba compiles a ``NamedTuple`` of arrays and
scalars as it compiles a tuple (static field access, no run-time cost), so a field is read by its
name in the kernels and in Python alike. The records are built only by the factories of this
module (``step_model``, ``solver_work``, ``solver_cache``, ``history``, ``vec_state``, ...); a
record that must change (the vector env's ``ag`` array when a longer episode comes) is rebuilt with
``_replace``, never re-packed by hand.

Records
-------
``StepModel``      constant: the discrete matrices of eq. 15, the friction law and the method
``SolverCache``    mutable, per bridge: the LU factorisation reused while the stuck set holds
``SolverWork``     scratch of one step (one row per thread in the batched kernels)
``History``        per-substep outputs of ``kernel._steps_plain``: states, forces, status, velocities
``ActionMap``      constant: which action drives each friction element, its multiplier range, the
                   actuator lag and rate limit of one substep
``MeasureProgram`` constant: the observation, reward and peak program of ``env_kernels._measure``
``EpisodeParams``  constant: termination, penalty, control step, noise, the time-limit cap
``VecState``       mutable, one row per bridge: the vector env's whole per-bridge state
``VecResults``     per vector step: rewards, flags, the info matrix
``VecWork``        scratch of one control step, one row per thread
``MeasureRows``    constant: the output rows and energy matrices of the J1-J10 accumulators

Named slots (module-level ints: numba folds them as compile-time constants). ``OUT_*``: the
entries of a control step's ``out`` row [kN, cm, m as named]; ``TERM_*``: the reward terms (their
weights ``MeasureProgram.weights[TERM_*]``, their signed values ``out[OUT_TERMS + TERM_*]``);
``OBS_*``: the observation kinds; ``PEAK_*``: the blocks of the running peaks; ``INFO_*``: the rows
of the step-info matrix, in the order of ``INFO_KEYS``; ``MROW_*`` and ``MEAS_*``: the rows and
the blocks of the J accumulators (``measure_size``).

Units: SI in every record (forces N, displacements m, ag m/s^2, times s).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import types
from numba.extending import typeof_impl

# --- a control step's ``out`` row (env_kernels._measure writes it, every reader indexes it) ---
OUT_SHEAR = 0  # max pier base shear of the step [kN]
OUT_DISP = 1  # max deck displacement DB [cm]
OUT_FORCE = 2  # max |device force| [kN]
OUT_ABUTMENT = 3  # max |abutment force| [kN]
OUT_SLIDING = 4  # max |DB - DP| [m] (the termination test)
OUT_ACTION_CHANGE = 5  # mean |a - a_prev| / 2 of the step (from _prepare) [-]
OUT_TERMS = 6  # first of the N_TERMS signed reward terms
# --- reward terms: weight index, scale index and out slot ``OUT_TERMS + TERM_*`` ---
TERM_SHEAR, TERM_DISP, TERM_FORCE, TERM_ACTION = range(4)
N_TERMS = 4
N_SCALES = 3  # shear, disp and force have a scale; the action change is normalised already
OUT_REWARD = OUT_TERMS + N_TERMS  # the sum of the terms (no termination penalty)
N_OUT = OUT_REWARD + 1

# --- observation kinds of ``MeasureProgram.okind`` ---
OBS_LIN = 0  # row ``oidx`` of the linear map ``lin @ [z; f; ag]``
OBS_VEL = 1  # sliding velocity of friction element ``oidx``
OBS_RATIO = 2  # friction force / current capacity of element ``oidx``
OBS_STUCK = 3  # stick flag (1 stuck) of element ``oidx``
OBS_FORCE = 4  # friction force of element ``oidx``
OBS_AG = 5  # ground acceleration
OBS_ACT = 6  # previous action entry ``oidx``
OBS_PEAK = 7  # running peak: block ``oidx`` < PEAK_AR_BLOCK max over piers, else entry 5 n_piers + oidx - 5
OBS_CAP = 8  # applied capacity multiplier of friction element ``oidx`` (the actuator's output)

# --- running peaks: blocks of n_piers entries, then two scalars (``peak_size``) ---
PEAK_VP, PEAK_MP, PEAK_DP, PEAK_DB, PEAK_SLIDING = range(5)  # block b: [b * n_piers, ...)
PEAK_AR_BLOCK = 5  # |AR| at index 5 * n_piers
PEAK_FD_OFFSET = 1  # |FD| at index 5 * n_piers + 1
#: the benchmark reward's inverse references 1/VP_iso, 1/DB_iso, 1/F_hinged (0: no term), set at
#: reset at indices 5 * n_piers + PEAK_REF_OFFSET + (TERM_SHEAR, TERM_DISP, TERM_FORCE)
PEAK_REF_OFFSET = 2

# --- the step-info matrix of the vector env, and the single env's info keys, in this order ---
INFO_KEYS = ("time", "reward_shear", "reward_disp", "reward_force", "reward_action",
             "reward_termination", "pier_shear_kN", "deck_disp_cm", "device_force_kN",
             "abutment_force_kN", "max_sliding_cm")  # fmt: skip
INFO_TIME = 0
INFO_TERMS = 1  # reward_shear ... reward_action: INFO_TERMS + TERM_*
INFO_TERMINATION = 5
INFO_RAW = 6  # pier_shear_kN ... abutment_force_kN: INFO_RAW + OUT_SHEAR ... OUT_ABUTMENT
INFO_SLIDING = 10  # max_sliding_cm
N_INFO = 11

# the linear part of the stepper (kernel._steps_plain)
FULL, MODAL = 0, 1

#: a state entry [m, m/s] or force [N] beyond this is out of range: products of two such stay
#: finite (the outputs, energies and observations computed from the state), NaN and inf are too
STATE_LIMIT = 1e100

# --- the J1-J10 accumulators of ``vec_kernel.vec_step_measured`` (one row per bridge): blocks of
# n_piers entries, then the energies and the state at the last sample (``measure_size``) ---
MROW_VP, MROW_MP, MROW_DB, MROW_ACC = range(4)  # the rows of ``MeasureRows``, n_piers each
N_MROWS = 4
MEAS_ACC_PEAK = 0  # block 0: peak |absolute deck acceleration| per pier [m/s^2]
MEAS_SUM = 1  # blocks 1 ... 4: sum over steps of (x_k^2 + x_{k+1}^2) / 2 of the rows MROW_*
MEAS_PREV = MEAS_SUM + N_MROWS  # blocks 5 ... 8: x^2 of the rows at the last sample
MEAS_BLOCKS = MEAS_PREV + N_MROWS  # then q + 1 energies: int v_j f_j dt (element j), int qd'E ag dt


def measure_size(n_piers: int, n2: int, q: int) -> int:
    """Entries of a row of J accumulators: ``MEAS_BLOCKS`` blocks of ``n_piers``, ``q + 1``
    energies, then the stepper state (``n2``) and the friction forces (``q``) at the last sample."""
    return MEAS_BLOCKS * n_piers + (q + 1) + n2 + q


def peak_size(n_piers: int) -> int:
    """Entries of the running-peak vector: five blocks of ``n_piers``, then |AR| and |FD|, then
    the three inverse references of the benchmark reward (``PEAK_REF_OFFSET``)."""
    return 5 * n_piers + 5


class StepModel(NamedTuple):
    """The constant model of ``kernel._steps_plain`` (see the kernel's doc for the equations)."""

    linear: int  # FULL or MODAL
    A: np.ndarray  # (2n, 2n) discrete state matrix (FULL)
    a11: np.ndarray  # (n,) its four diagonals (MODAL: 2x2-block diagonal)
    a12: np.ndarray
    a21: np.ndarray
    a22: np.ndarray
    B0: np.ndarray  # (q, 2n) friction input at the step start, transposed
    B1: np.ndarray  # (q, 2n) friction input at the step end, transposed
    E0: np.ndarray  # (2n,) ground input at the step start
    E1: np.ndarray  # (2n,) ground input at the step end
    Cv: np.ndarray  # (q, n) sliding velocities from the velocity half of z
    D: np.ndarray  # (q, q) v = v_hat + D f
    K: np.ndarray  # (q, n) stick gain f = K z_hat (empty: no fast path)
    W: np.ndarray  # (q,) normal loads [N]
    mu_max: np.ndarray  # (q,) friction law mu(|v|) = mu_max - (mu_max - mu_min) exp(-rate |v|)
    mu_min: np.ndarray
    rate: np.ndarray  # [s/m]
    method: int  # shear_balance.EXACT or PAPER
    # the hold of the stuck pier hinges (``hinge_hold``; all empty without hinges): h hinge sliders
    Hx: np.ndarray  # (h,) int64 friction index of each hinge slider
    Bq: np.ndarray  # (h, 2n) state response to the hold force (a bubble in the step), transposed
    Cu: np.ndarray  # (h, n) slider displacement from the displacement half of z
    Dx: np.ndarray  # (q + h, q + h) [v; du] = [v_hat; du_hat] + Dx [f; g]


class SolverCache(NamedTuple):
    """The LU of ``D`` over the stuck set, reused while it holds (one bridge, or rows)."""

    lu: np.ndarray  # (q, q)
    piv: np.ndarray  # (2q,) int64
    mask: np.ndarray  # (q,) bool: the stuck set factorised
    m: np.ndarray  # (1,) int64: its size, -1 none


class SolverWork(NamedTuple):
    """Scratch of one step (``shear_balance.solve_box`` and ``kernel._steps_plain``)."""

    f: np.ndarray  # (q,)
    vhat: np.ndarray  # (q,)
    cap: np.ndarray  # (q,)
    zhat: np.ndarray  # (2n,)
    mask: np.ndarray  # (q,) bool
    rhs: np.ndarray  # (q,)
    sol: np.ndarray  # (q,)


class History(NamedTuple):
    """Per-step outputs of ``kernel._steps_plain``: rows of states, forces, status, sliding
    velocities and solver counts."""

    Z: np.ndarray  # (m, 2n) stepper coordinates
    F: np.ndarray  # (m, q) [N]
    S: np.ndarray  # (m, q) int8
    V: np.ndarray  # (m, q) [m/s]
    iters: np.ndarray  # (m,) int32
    G: np.ndarray  # (m, h) the hold forces of the hinge sliders [N or N m] (h = 0: none)


class ActionMap(NamedTuple):
    """The action map of ``env_kernels._prepare``."""

    ctrl: np.ndarray  # (q,) int64: the action entry driving each element, -1 none
    lo: np.ndarray  # (q,) multiplier at level 0
    hi: np.ndarray  # (q,) multiplier at level 1
    decay: float  # exp(-dt / tau) of the actuator lag, 0 none
    max_step: float  # largest level change per substep (rate limit x dt), inf none


class MeasureProgram(NamedTuple):
    """The program of ``env_kernels._measure`` (built by ``env_kernels.measure_program``)."""

    convert: bool  # the stepper is modal: Td, Tv map its states to the physical entries read
    Om4: np.ndarray  # output rows in the stepper's coordinates, blocks of four rows
    orow: np.ndarray  # entries of y they fill
    dsel: np.ndarray  # physical displacement entries read by lin
    vsel: np.ndarray  # physical velocity entries read by lin
    Td: np.ndarray
    Tv: np.ndarray
    lptr: np.ndarray  # lin in CSR form
    lcol: np.ndarray
    lval: np.ndarray
    lag: np.ndarray  # lin's ground-acceleration column
    law: np.ndarray  # (4, q): normal load, mu_max, mu_min, rate
    n_piers: int
    n_abutment: int  # abutment-force rows
    device: int  # friction index of the device, -1 none
    weights: np.ndarray  # (N_TERMS,) reward weights
    scales: np.ndarray  # (N_SCALES,) reward scales [N, m, N]
    okind: np.ndarray  # (n_obs,) OBS_* kinds
    oidx: np.ndarray
    oscale: np.ndarray  # 1 / scale of each entry
    benchmark: bool  # the benchmark reward (increments of the normalised running peaks)


class EpisodeParams(NamedTuple):
    """Episode end, penalty and noise of the envs (``env_kernels._finish``)."""

    displacement_capacity: float  # [m]
    termination_penalty: float
    control_dt: float  # [s]
    noise_std: float  # [normalised units]
    max_steps: int  # the TimeLimit cap
    window_terminates: bool  # the end of the window terminates (benchmark reward), else truncates


class VecState(NamedTuple):
    """The vector env's per-bridge state, row ``b`` for bridge ``b``."""

    a_prev: np.ndarray  # (N, n_act) previous clipped action
    level: np.ndarray  # (N, q) applied actuator level
    z: np.ndarray  # (N, 2n) stepper state
    f: np.ndarray  # (N, q) friction forces [N]
    w_prev: np.ndarray  # (N,) ag at the last step end [m/s^2]
    status: np.ndarray  # (N, q) int8
    v: np.ndarray  # (N, q) sliding velocities [m/s]
    ag: np.ndarray  # (N, >= n_steps + 1) ag on the dt grid [m/s^2]
    k: np.ndarray  # (N,) int64 control steps taken
    n_ctrl: np.ndarray  # (N,) int64 episode length
    lu: np.ndarray  # the rows of a SolverCache (flat: numba's parallel loops take no nesting)
    piv: np.ndarray
    cache_mask: np.ndarray
    cache_m: np.ndarray
    obs: np.ndarray  # (N, n_obs) float32
    peak: np.ndarray  # (N, peak_size) running peaks (SI)
    noise: np.ndarray  # (N, NOISE_BLOCK, n_sensor) standard normal draws ahead
    noise_ptr: np.ndarray  # (N,) int64 next row of ``noise``


class VecResults(NamedTuple):
    """Per vector step results."""

    reward: np.ndarray  # (N,)
    term: np.ndarray  # (N,) bool
    trunc: np.ndarray  # (N,) bool
    done: np.ndarray  # (N,) bool, set when an episode ends
    info: np.ndarray  # (N_INFO, N) rows INFO_*


class VecWork(NamedTuple):
    """Scratch of one control step; row ``t`` for the chunk of work row ``t``."""

    cap: np.ndarray  # (T, sub, q) capacity multipliers
    Z: np.ndarray  # the rows of a History (T, sub, ...), flat as in VecState
    F: np.ndarray
    S: np.ndarray
    V: np.ndarray
    iters: np.ndarray
    G: np.ndarray
    Zp: np.ndarray  # (T, sub, 2n) physical states read by lin
    y: np.ndarray  # (T, n_y) output rows
    out: np.ndarray  # (T, N_OUT)
    f: np.ndarray  # the rows of a SolverWork (T, ...)
    vhat: np.ndarray
    wcap: np.ndarray
    zhat: np.ndarray
    mask: np.ndarray
    rhs: np.ndarray
    sol: np.ndarray


class MeasureRows(NamedTuple):
    """The constant program of the J accumulators (``env_kernels._accumulate``; built by
    ``fpb_env.envs.measured.measure_rows``), in the stepper's own coordinates.

    ``Rz, Rf, Rg``: the rows ``MROW_*`` (n_piers each: pier base shear and moment, deck
    displacement at the bearings, absolute deck acceleration) ``x = Rz z + Rf f + Rg ag``.
    The energies: with ``p = [f; ag]`` linear within a step (``p0`` at its start, slope ``s``),
    ``int v_r p_r dt = (Ez0 z0 + Ep0 p0 + Es0 s)_r p0_r + (Ez1 z0 + Ep1 p0 + Es1 s)_r s_r`` for
    the power rows ``r`` (each friction element's sliding velocity, then ``E' q_dot``): the
    Gauss-Legendre sums of ``analysis.metrics.energy_by_element`` folded into matrices.
    """

    Rz: np.ndarray  # (N_MROWS * n_piers, n2)
    Rf: np.ndarray  # (N_MROWS * n_piers, q)
    Rg: np.ndarray  # (N_MROWS * n_piers,)
    Ez0: np.ndarray  # (q + 1, n2)
    Ez1: np.ndarray
    Ep0: np.ndarray  # (q + 1, q + 1)
    Ep1: np.ndarray
    Es0: np.ndarray
    Es1: np.ndarray
    n_piers: int
    dt: float  # [s]
    # the hinge holds' bubbles g phi(tau) (hinge_hold; all empty without holds): each power row
    # gains (Eg0 g) p0_r + (Eg1 g) s_r, and the row of held slider Hx[j] also
    # g_j (Fz z0 + Fp p0 + Fs s + Fg g)_j (the bubble force on the in-step velocity)
    Hx: np.ndarray  # (h,) int64
    Eg0: np.ndarray  # (q + 1, h)
    Eg1: np.ndarray
    Fz: np.ndarray  # (h, n2)
    Fp: np.ndarray  # (h, q + 1)
    Fs: np.ndarray
    Fg: np.ndarray  # (h, h)


class _Held:
    """The type of :data:`HELD` (one instance, pickled by name)."""

    __slots__ = ()

    def __reduce__(self) -> str:
        return "HELD"


#: the ``held`` argument of the stepping entry points (``kernel.run_steps``, ``run_batch``, ``ref_kernel``,
#: ``vec_kernel``) for a model with hinge holds; None without. Numba types it ``Literal[bool](True)``
#: (``_typeof_held``), None ``none``, and prunes each entry point's ``if held is None`` on that type before
#: inlining, so each compiles only the loop its model needs (both had made the first call 2-3x slower,
#: issue 20). Any other ``held`` (``True``) compiles both loops: slower to compile, the same results.
HELD = _Held()


@typeof_impl.register(_Held)
def _typeof_held(val: _Held, c: Any) -> types.BooleanLiteral:
    return types.literal(True)


def hold_flag(holds: int) -> _Held | None:
    """The ``held`` argument of the stepping entry points for a model with ``holds`` hinge holds
    (``Stepper.holds``): :data:`HELD` or None."""
    return HELD if holds > 0 else None


def plain(record: tuple) -> tuple:
    """A record as the plain tuple the compiled entry points take (they name it again inside:
    numba's dispatcher types a plain tuple in C, a NamedTuple in Python, ~1.5 us per call)."""
    return tuple(record)


def entry_point(dispatcher: Any, *args: Any) -> Any:
    """The compiled entry point of the numba ``dispatcher`` for the types of ``args`` (loaded
    from the cache or compiled now): called with arguments of exactly these types (the same
    dtypes, dimensions and layouts; arrays may be other arrays of the same type), it skips the
    dispatcher's type resolution, about 0.1 us per array. For the envs' own per-step calls,
    whose arguments are their own buffers; anything else goes through the dispatcher."""
    return dispatcher.compile(tuple(dispatcher.typeof_pyval(a) for a in args))


# --- factories ---------------------------------------------------------------------------------
def step_model(**fields: Any) -> StepModel:
    """A ``StepModel`` with C-contiguous arrays (the fields by name; ``Hx`` int64, the rest
    float64). The hinge hold fields default to empty (no hinges): ``Hx``, ``Bq``, ``Cu``, and
    ``Dx = D``."""
    n2 = np.asarray(fields["E0"]).shape[0]
    fields.setdefault("Hx", np.zeros(0, dtype=np.int64))
    fields.setdefault("Bq", np.zeros((0, n2)))
    fields.setdefault("Cu", np.zeros((0, n2 // 2)))
    fields.setdefault("Dx", fields["D"])
    arr = {k: (np.ascontiguousarray(v, dtype=np.int64 if k == "Hx" else float) if isinstance(v, np.ndarray) else v)
           for k, v in fields.items()}  # fmt: skip
    return StepModel(**arr)


def solver_cache(q: int, rows: int | None = None) -> SolverCache:
    """An empty LU cache for ``q`` friction elements (one bridge, or ``rows`` bridges)."""
    qq = max(q, 1)
    lead = () if rows is None else (rows,)
    return SolverCache(np.zeros((*lead, qq, qq)), np.zeros((*lead, 2 * qq), dtype=np.int64),
                       np.zeros((*lead, qq), dtype=np.bool_),
                       np.full((*lead, 1), -1, dtype=np.int64))  # fmt: skip


def clear_cache(cache: SolverCache, index: Any = slice(None)) -> None:
    """Forget the factorisations of rows ``index`` (or of the single bridge)."""
    cache.lu[index] = 0.0
    cache.piv[index] = 0
    cache.mask[index] = False
    cache.m[index] = -1


def solver_work(q: int, n2: int, rows: int | None = None) -> SolverWork:
    """Scratch of one step, exactly ``q`` wide (the solver takes q from them); ``rows`` rows."""
    lead = () if rows is None else (rows,)
    e = np.zeros
    return SolverWork(e((*lead, q)), e((*lead, q)), e((*lead, q)), e((*lead, n2)),
                      e((*lead, q), dtype=np.bool_), e((*lead, q)), e((*lead, q)))  # fmt: skip


def history(m: int, n2: int, q: int, rows: int | None = None, h: int = 0) -> History:
    """History rows for ``m`` steps (``rows`` copies); ``h`` hinge holds."""
    lead = () if rows is None else (rows,)
    e = np.zeros
    return History(e((*lead, m, n2)), e((*lead, m, q)), e((*lead, m, q), dtype=np.int8),
                   e((*lead, m, q)), e((*lead, m), dtype=np.int32), e((*lead, m, h)))  # fmt: skip


def action_map(ctrl: np.ndarray, lo: np.ndarray, hi: np.ndarray, decay: float,
               max_step: float) -> ActionMap:  # fmt: skip
    """An ``ActionMap`` with typed arrays."""
    return ActionMap(np.ascontiguousarray(ctrl, dtype=np.int64), np.ascontiguousarray(lo, dtype=float),
                     np.ascontiguousarray(hi, dtype=float), float(decay), float(max_step))  # fmt: skip


def episode_params(displacement_capacity: float, termination_penalty: float, control_dt: float,
                   noise_std: float, max_steps: int,
                   window_terminates: bool = False) -> EpisodeParams:  # fmt: skip
    """An ``EpisodeParams`` with Python scalars of fixed types."""
    return EpisodeParams(float(displacement_capacity), float(termination_penalty), float(control_dt),
                         float(noise_std), int(max_steps), bool(window_terminates))  # fmt: skip


def vec_state(N: int, n_act: int, n2: int, q: int, n_obs: int, n_peak: int, n_noise_rows: int,
              n_sensor: int, h: int = 0) -> VecState:  # fmt: skip
    """The zero state of ``N`` bridges (``ag`` one column wide: grown by ``_replace``); ``h``
    hinge holds (the solver's width is ``q + h``)."""
    z = np.zeros
    return VecState(z((N, n_act)), z((N, q)), z((N, n2)), z((N, q)), z(N), z((N, q), dtype=np.int8),
                    z((N, q)), z((N, 1)), z(N, dtype=np.int64), np.ones(N, dtype=np.int64),
                    *solver_cache(q + h, N), z((N, n_obs), dtype=np.float32), z((N, n_peak)),
                    z((N, n_noise_rows, n_sensor)), np.full(N, n_noise_rows, dtype=np.int64))  # fmt: skip


def vec_cache(st: VecState) -> SolverCache:
    """The ``SolverCache`` rows of a ``VecState`` (the same arrays)."""
    return SolverCache(st.lu, st.piv, st.cache_mask, st.cache_m)


def vec_results(N: int) -> VecResults:
    """Result arrays of a vector step."""
    z = np.zeros
    return VecResults(z(N), z(N, dtype=np.bool_), z(N, dtype=np.bool_), z(N, dtype=np.bool_),
                      z((N_INFO, N)))  # fmt: skip


def vec_work(rows: int, sub: int, n2: int, q: int, n_y: int, h: int = 0) -> VecWork:
    """Scratch of a control step, ``rows`` rows (one per thread chunk, spaced apart); ``h``
    hinge holds."""
    z = np.zeros
    return VecWork(z((rows, sub, q)), *history(sub, n2, q, rows, h), z((rows, sub, n2)), z((rows, n_y)),
                   z((rows, N_OUT)), *solver_work(q + h, n2, rows))  # fmt: skip

"""The compiled step of N bridges of one model: ``vec_step``, the core of the vector env.

One call does a whole control step of every bridge, in parallel over the bridges (numba ``prange``):
the action mapping (``env_kernels._prepare``), the exact shear-balance steps
(``kernel._steps_plain`` or ``held_core._steps_held``, the core of ``kernel.run_steps``), the
observation, reward terms and running peaks (``env_kernels._measure``, the single env's own),
termination and truncation. Each bridge gets bit for bit the floating-point values of the single env
(the same functions on the same states); ``tests/test_vector_env.py`` checks it. No episode
histories are kept.

Speed. A call of a compiled function costs two atomic reference-count updates per array argument
(and per array view made); that dominated the vector step (and makes threads contend for the shared
arrays' counters). So ``_chunk``, the step of a chunk of bridges, is compiled without reference
counting (``_nrt=False``: it allocates nothing; the arrays belong to the caller), and what it calls
is inlined into it (``inline="always"``: ``_start``, ``_rows`` and ``_end``, the step of one bridge
around its stepping loop, the loop, ``_measure`` and, from their own Python source,
``env_kernels._prepare``, ``shear_balance.solve_box``), their arguments grouped in the records of
``layout`` (CPython passes a call of more than 30 arguments as ``*args``, which numba cannot
inline). ``_chunk`` itself is not inlined into ``vec_step``: numba 0.68 drops a statement when it
does. A call passes the tuples by value (about 100 ns), hence one call per chunk, not per bridge:
1.3x faster at N = 256. The bridges are split into one chunk per row of the work arrays (``prange``
over the chunks), so each thread has its own work arrays, which stay in cache; the rows are
``THREAD_STRIDE`` apart, so no two threads write to one cache line. (Not ``numba.get_thread_id()``
for the row: cached, it fails to link when reloaded, numba 0.68.) Both functions are cached.
``vec_step_measured`` and ``_chunk_measured`` are the same step plus the J1-J10 accumulators of each
bridge (``accumulators._accumulate``), for the batched evaluation (``fpb_env.envs.measured``).
``shear_balance._paper_step`` allocates and sets ``_nrt=True`` itself: a callee inherits
``_nrt=False`` from its caller otherwise.

Numba's cache keys a function by its own file only, and these inline code from
``kernel.py``, ``shear_balance.py`` and ``env_kernels.py``: ``fpb_env._compiled._cache`` keys the
cache of every function in this folder by the digest of all its sources instead.

Units: SI (forces N, displacements m, ag m/s^2); ``out`` and ``info`` by the slots of ``layout``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .accumulators import _accumulate
from .env_kernels import _finish, _measure, _prepare, add_noise
from .held_core import _steps_held
from .kernel import _steps_plain
from .layout import (  # noqa: F401  (re-exported)
    INFO_KEYS,
    N_OUT,
    ActionMap,
    EpisodeParams,
    History,
    MeasureProgram,
    MeasureRows,
    SolverCache,
    SolverWork,
    StepModel,
    VecResults,
    VecState,
    VecWork,
)

THREAD_STRIDE = 128  # row spacing of the per-thread work arrays: no false sharing
#: added to ``vec_step``'s count of ended episodes for each bridge whose state is not finite
NON_FINITE = 1 << 32


# the same functions (their Python source), inlined where they are called
_prepare_i = njit(inline="always")(_prepare.py_func)


@njit(inline="always")
def _start(b, t, active, actions, amap, st, res, work):  # pragma: no cover
    """The start of bridge ``b``'s control step (see ``vec_step``): False, with zero ``info``,
    reward and flags, if it is not active; else True, with the capacity multipliers of its
    substeps in ``work.cap[t]`` (the actuators, ``env_kernels._prepare``)."""
    if not active[b]:
        info = res.info
        for i in range(info.shape[0]):
            info[i, b] = 0.0
        res.reward[b] = 0.0
        res.term[b] = False
        res.trunc[b] = False
        return False
    _prepare_i(actions[b], st.a_prev[b], st.level[b], amap, work.cap[t], work.out[t])
    return True


@njit(inline="always")
def _rows(b, t, st, work):  # pragma: no cover
    """The ``History`` and ``SolverWork`` of work row ``t``, bridge ``b``'s ``SolverCache`` and
    its ag at the ends of this control step's substeps (views)."""
    sub = work.cap.shape[1]
    off = st.k[b] * sub
    h = History(work.Z[t], work.F[t], work.S[t], work.V[t], work.iters[t], work.G[t])
    cache = SolverCache(st.lu[b], st.piv[b], st.cache_mask[b], st.cache_m[b])
    sw = SolverWork(work.f[t], work.vhat[t], work.wcap[t], work.zhat[t], work.mask[t], work.rhs[t],
                    work.sol[t])  # fmt: skip
    agb = st.ag[b]
    return h, cache, sw, agb[off + 1 : off + 1 + sub]


@njit(inline="always")
def _end(b, t, w, prog, st, res, work, ep):  # pragma: no cover
    """The end of bridge ``b``'s control step after its substeps (``w``: the last ag, NaN if its
    state is not finite): observation, peaks, reward and flags. Returns 1 if its episode ended,
    plus ``NON_FINITE`` if its state is not finite."""
    st.w_prev[b] = w
    ob = work.out[t]
    cb = work.cap[t]
    off = st.k[b] * cb.shape[0]
    obs = st.obs[b]
    _measure(prog, work.Z[t], work.Zp[t], work.F[t], work.V[t], work.S[t], cb, st.ag[b], off, st.a_prev[b],
             work.y[t], obs, ob, st.peak[b])  # fmt: skip
    if ep.noise_std > 0.0:  # observation noise: the next row of this bridge's block
        row = st.noise_ptr[b]
        add_noise(obs, ep.noise_std, st.noise[b, row])
        st.noise_ptr[b] = row + 1
    kb = st.k[b] + 1
    st.k[b] = kb
    reward, te, tr = _finish(ob, kb, st.n_ctrl[b], ep, res.info[:, b])
    res.reward[b] = reward
    res.term[b] = te
    res.trunc[b] = tr
    flag = 0 if w - w == 0.0 else NON_FINITE
    if te or tr:
        res.done[b] = True
        return 1 + flag
    return flag


# A bridge's control step is _start, the substeps, _end. The substeps are called here, in each
# chunk's own body, under ``if held is None``: numba prunes it by the type of ``held`` before
# inlining, so a chunk inlines and compiles one loop only (``kernel``, before ``run_steps``).
@njit(cache=True, _nrt=False)
def _chunk(lo, hi, t, active, actions, amap, mdl, held, prog, st, res, work, ep):  # pragma: no cover
    """Bridges ``lo ... hi - 1`` with the work row ``t``: one call per chunk, not per bridge
    (a call passes the argument records by value: ~100 ns a bridge); returns the episodes
    ended (plus ``NON_FINITE`` per bridge whose state is not finite)."""
    a, m, p, s = ActionMap(*amap), StepModel(*mdl), MeasureProgram(*prog), VecState(*st)
    r, w, e = VecResults(*res), VecWork(*work), EpisodeParams(*ep)
    ended = 0
    for b in range(lo, hi):
        if not _start(b, t, active, actions, a, s, r, w):
            continue
        h, cache, sw, ag = _rows(b, t, s, w)
        if held is None:
            wb = _steps_plain(m, s.z[b], s.f[b], s.w_prev[b], s.status[b], s.v[b], ag, w.cap[t], h, cache, sw)
        else:
            wb = _steps_held(m, s.z[b], s.f[b], s.w_prev[b], s.status[b], s.v[b], ag, w.cap[t], h, cache, sw)
        ended += _end(b, t, wb, p, s, r, w, e)
    return ended


@njit(cache=True, parallel=True)
def vec_step(parallel, active, actions, amap, mdl, held, prog, st, res, work, ep):  # pragma: no cover
    """One control step of every bridge ``b`` with ``active[b]`` (inactive ones get zero
    ``info``, reward and flags), over numba threads if ``parallel``.

    ``actions`` (N, n_act); the records of ``layout``: ``amap`` the ``ActionMap``, ``mdl`` the
    stepper's ``StepModel`` (``held`` its hold flag, ``layout.hold_flag``), ``prog`` the
    ``MeasureProgram``, ``st`` the ``VecState`` (row ``b`` per bridge: actuator state, stepper state
    and LU cache, ag on the dt grid with entry 0 at t = 0, control-step counter and episode length,
    the float32 observation, the running peaks, and the standard normal noise drawn ahead: row
    ``noise[b, noise_ptr[b]]``, times ``ep.noise_std``, is added to the sensor entries), ``res`` the
    ``VecResults`` (``done[b]`` set when the episode ends, column ``b`` of ``info`` the rows
    ``INFO_*``), ``work`` the ``VecWork`` (row ``t`` for the chunk ``t / THREAD_STRIDE``), ``ep``
    the ``EpisodeParams``: all as plain tuples (``layout.plain``; ``_chunk`` names them again).

    Returns the number of episodes that ended plus ``NON_FINITE`` times the number of bridges
    whose state is not finite, or -1, stepping nothing, if an entry of ``actions`` is not
    finite.
    """
    nb = active.size
    for b in range(nb):
        for i in range(actions.shape[1]):
            if not np.isfinite(actions[b, i]):
                return -1
    ended = 0
    if parallel:  # one chunk of bridges per row of the work arrays
        n_chunks = VecWork(*work).out.shape[0] // THREAD_STRIDE
        for c in prange(n_chunks):
            ended += _chunk(c * nb // n_chunks, (c + 1) * nb // n_chunks, c * THREAD_STRIDE, active,
                            actions, amap, mdl, held, prog, st, res, work, ep)  # fmt: skip
    else:  # no thread hand-off for a few bridges
        lo = nb - nb  # an int64, not the literal 0: one specialisation of _chunk for both branches
        ended = _chunk(lo, nb, lo, active, actions, amap, mdl, held, prog, st, res, work, ep)
    return ended


@njit(cache=True)
def vec_step_serial(parallel, active, actions, amap, mdl, held, prog, st, res, work, ep):  # pragma: no cover
    """``vec_step`` on the calling thread (``parallel`` is ignored): the same ``_chunk``, the
    same values. For the envs with fewer than ``PARALLEL_MIN_ENVS`` bridges, which never use
    threads: it spares them the compilation of ``vec_step``'s ``prange`` (10-30 s cold)."""
    nb = active.size
    for b in range(nb):
        for i in range(actions.shape[1]):
            if not np.isfinite(actions[b, i]):
                return -1
    lo = nb - nb  # as in vec_step: the int64 specialisation of _chunk
    return _chunk(lo, nb, lo, active, actions, amap, mdl, held, prog, st, res, work, ep)


@njit(cache=True, _nrt=False)
def _chunk_measured(lo, hi, t, active, actions, amap, mdl, held, prog, st, res, work, ep, mr,
                    meas):  # fmt: skip  # pragma: no cover
    """``_chunk`` that also adds each active bridge's step to its row of the J accumulators
    ``meas`` (``accumulators._accumulate``, from the substeps left in the work row ``t``)."""
    a, m, p, s = ActionMap(*amap), StepModel(*mdl), MeasureProgram(*prog), VecState(*st)
    r, w, e, j = VecResults(*res), VecWork(*work), EpisodeParams(*ep), MeasureRows(*mr)
    ended = 0
    sub = w.cap.shape[1]
    for b in range(lo, hi):
        k0 = s.k[b]
        if not _start(b, t, active, actions, a, s, r, w):
            continue
        h, cache, sw, ag = _rows(b, t, s, w)
        if held is None:  # pruned by the type of held, as in _chunk
            wb = _steps_plain(m, s.z[b], s.f[b], s.w_prev[b], s.status[b], s.v[b], ag, w.cap[t], h, cache, sw)
        else:
            wb = _steps_held(m, s.z[b], s.f[b], s.w_prev[b], s.status[b], s.v[b], ag, w.cap[t], h, cache, sw)
        ended += _end(b, t, wb, p, s, r, w, e)
        _accumulate(j, k0, w.Z[t], w.F[t], w.G[t], s.ag[b], k0 * sub, meas[b])
    return ended


@njit(cache=True, parallel=True)
def vec_step_measured(parallel, active, actions, amap, mdl, held, prog, st, res, work, ep, mr,
                      meas):  # fmt: skip  # pragma: no cover
    """``vec_step`` with the J1-J10 accumulators: ``mr`` the ``MeasureRows`` (a plain tuple),
    ``meas`` (N, ``layout.measure_size``) one row per bridge, initialised by the first step of
    each episode. The same return values as ``vec_step``."""
    nb = active.size
    for b in range(nb):
        for i in range(actions.shape[1]):
            if not np.isfinite(actions[b, i]):
                return -1
    ended = 0
    if parallel:
        n_chunks = VecWork(*work).out.shape[0] // THREAD_STRIDE
        for c in prange(n_chunks):
            ended += _chunk_measured(c * nb // n_chunks, (c + 1) * nb // n_chunks, c * THREAD_STRIDE,
                                     active, actions, amap, mdl, held, prog, st, res, work, ep, mr,
                                     meas)  # fmt: skip
    else:
        lo = nb - nb  # not the literal 0 (see vec_step)
        ended = _chunk_measured(lo, nb, lo, active, actions, amap, mdl, held, prog, st, res, work, ep, mr, meas)
    return ended


@njit(cache=True)
def vec_step_measured_serial(parallel, active, actions, amap, mdl, held, prog, st, res, work, ep, mr,
                             meas):  # fmt: skip  # pragma: no cover
    """``vec_step_measured`` on the calling thread (see ``vec_step_serial``)."""
    nb = active.size
    for b in range(nb):
        for i in range(actions.shape[1]):
            if not np.isfinite(actions[b, i]):
                return -1
    lo = nb - nb
    return _chunk_measured(lo, nb, lo, active, actions, amap, mdl, held, prog, st, res, work, ep, mr, meas)

"""Each stepping entry point compiles only the loop its model needs (issue 20's cold start).

The entry points (``kernel.run_steps``, ``_batch_chunk``, ``ref_kernel._ref_chunk``, the vector
env's chunks) take the model's hold flag ``held``, None without hinge holds and ``layout.HELD``
with them, typed ``none`` and ``Literal[bool](True)``, and call ``kernel._steps_plain`` or
``held_core._steps_held`` under an ``if held is None`` of their own body, which numba prunes by
that type before inlining. Compiling both loops in every entry point had made the first call on
an empty cache 2-3x slower.

The default tests check the flag and its types, that the steppers pass their model's flag, and
the signatures the simulator compiles. The ``expensive`` ones run numba's untyped pipeline
(bytecode, branch pruning, inlining: no typing, no LLVM; 9-14 s a test on the 2-core machine) on
the entry points with the argument types of a plain and of a hinged bridge, and look for the
fields only one loop reads: the hold matrices ``Bq``/``Cu``/``Dx`` (held) and ``method`` (plain).
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from numba import typeof
from numba.core import compiler, ir
from numba.core.compiler import CompilerBase, DefaultPassBuilder
from numba.core.compiler_machinery import FunctionPass, register_pass
from numba.core.registry import cpu_target

import fpb_env
from fpb_env._compiled import kernel, ref_kernel, vec_kernel
from fpb_env._compiled.layout import HELD, history, hold_flag, plain, solver_cache, solver_work
from fpb_env.model.hinge import PierHinge
from fpb_env.model.presets import paper_bridge
from fpb_env.motion.synthetic import default_motion
from fpb_env.sim import checks
from fpb_env.sim.simulator import Stepper

HELD_ONLY = {"Bq", "Cu", "Dx"}  # StepModel fields read by _steps_held only
PLAIN_ONLY = {"method"}  # read by _steps_plain only (the held loop is the exact method's)
BRIDGES = {"plain": {}, "hinged": {"pier_hinge": PierHinge(yield_moment=8.0e6, post_yield_ratio=0.05)}}


@register_pass(mutates_CFG=False, analysis_only=True)
class _StopUntyped(FunctionPass):
    """Ends the pipeline after the untyped passes, returning the IR."""

    _name = "fpb_test_stop_untyped"

    def __init__(self) -> None:
        FunctionPass.__init__(self)

    def run_pass(self, state):
        raise compiler._EarlyPipelineCompletion(state.func_ir)


class _UntypedOnly(CompilerBase):
    def define_pipelines(self):
        pm = DefaultPassBuilder.define_untyped_pipeline(self.state)
        pm.add_pass(_StopUntyped, "stop after the untyped passes")
        pm.finalize()
        return [pm]


def attributes_read(dispatcher, args) -> set[str]:
    """The attribute names the IR of ``dispatcher``'s function reads after numba's untyped passes
    (inlining and dead-branch pruning) for the numba types of ``args``."""
    argtypes = tuple(dispatcher.typeof_pyval(a) for a in args)
    func_ir = compiler.compile_extra(cpu_target.typing_context, cpu_target.target_context, dispatcher.py_func,
                                     argtypes, None, compiler.Flags(), {}, pipeline_class=_UntypedOnly)  # fmt: skip
    return {st.value.attr for blk in func_ir.blocks.values() for st in blk.body
            if isinstance(st, ir.Assign) and isinstance(st.value, ir.Expr) and st.value.op == "getattr"}  # fmt: skip


@pytest.fixture
def no_compile(monkeypatch):
    """Steppers built without compiling or running a kernel (no entry point, no energy check)."""
    monkeypatch.setattr(Stepper, "_fast_kernel", lambda self: None)
    monkeypatch.setattr(checks._state, "running", True, raising=False)


def test_the_hold_flag():
    assert hold_flag(0) is None and hold_flag(1) is HELD and hold_flag(4) is HELD
    assert str(typeof(HELD)) == "Literal[bool](True)" and str(typeof(None)) == "none"
    assert kernel.run_steps.typeof_pyval(HELD) != kernel.run_steps.typeof_pyval(True)  # a literal, not a bool
    assert pickle.loads(pickle.dumps(HELD)) is HELD


def test_the_stepper_passes_its_models_flag(no_compile):
    assert Stepper(paper_bridge("isolated"), 0.01).hold_flag is None
    hinged = paper_bridge("isolated", **BRIDGES["hinged"])
    assert Stepper(hinged, 0.01).hold_flag is HELD
    assert Stepper(hinged, 0.01, method="paper").hold_flag is None  # the paper's method has no holds


def test_simulate_compiles_the_flags_type():
    gm = default_motion().truncated(1.0)
    for name, kw in BRIDGES.items():
        res = fpb_env.simulate(paper_bridge("isolated", **kw), gm, dt=0.01, duration=1.0)
        assert (res.hold_force is not None) == (name == "hinged")
    held_types = {str(sig[1]) for sig in kernel.run_steps.signatures}
    assert {"none", "Literal[bool](True)"} <= held_types, held_types


@pytest.mark.expensive
@pytest.mark.parametrize("name", list(BRIDGES))
def test_each_entry_point_keeps_only_its_models_loop(no_compile, name):
    s = Stepper(paper_bridge("isolated", **BRIDGES[name]), 0.01)
    q, h = s.model.n_friction, s.holds
    assert (h > 0) == (name == "hinged")
    single = (s.kernel_model, s.hold_flag, s._z, s._f, 0.0, s._status, s._v, np.zeros(1), np.zeros((1, q)),
              s._khist, s._cache, s._work)  # fmt: skip
    rows, n2 = 2, 2 * s.model.n_dof
    zb, fb, sb, vb = np.zeros((rows, n2)), np.zeros((rows, q)), np.zeros((rows, q), np.int8), np.zeros((rows, q))
    cache, hist = plain(solver_cache(q + h, rows)), plain(history(4, n2, q, rows, h))
    work = plain(solver_work(q + h, n2, rows))
    batch = (0, 1, 0, s.kernel_model, s.hold_flag, zb, fb, np.zeros(rows), sb, vb, np.zeros((rows, 4)),
             np.zeros((rows, 4, q)), np.zeros(rows, np.int64), cache, hist, work)  # fmt: skip
    ref = (0, 1, 0, s.kernel_model, s.hold_flag, np.zeros((1, 5)), np.ones(1, np.int64), np.ones((1, q)),
           np.zeros((s.model.n_dof, 4)), 2, -1, np.zeros((1, 3)), zb, fb, sb, vb, np.zeros((rows, 4, q)), cache,
           hist, work)  # fmt: skip
    for dispatcher, args in ((kernel.run_steps, single), (kernel._batch_chunk, batch), (ref_kernel._ref_chunk, ref)):
        read = attributes_read(dispatcher, args)
        if name == "hinged":
            assert HELD_ONLY <= read and not PLAIN_ONLY & read, dispatcher
        else:
            assert PLAIN_ONLY <= read and not HELD_ONLY & read, dispatcher


@pytest.mark.expensive
@pytest.mark.parametrize("name", list(BRIDGES))
def test_the_vector_envs_chunk_keeps_only_its_models_loop(no_compile, name):
    from fpb_env.envs.vector_env import FPBBridgeVectorEnv

    kw = {"bridge": BRIDGES[name]} if BRIDGES[name] else {}
    env = FPBBridgeVectorEnv(2, synthetic_duration=3.0, tail_duration=1.0, **kw)
    args = (0, 2, 0, env._all, np.zeros((2, env._n_act)), *env._kargs)
    read = attributes_read(vec_kernel._chunk, args)
    if name == "hinged":
        assert HELD_ONLY <= read and not PLAIN_ONLY & read
    else:
        assert PLAIN_ONLY <= read and not HELD_ONLY & read

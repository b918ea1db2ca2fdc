"""Benchmarks of fpb_env: speed, accuracy vs cost, OpenSees side by side, env and viaduct scaling.

Sections (each prints a table; ``--out`` writes everything as JSON):

1. Simulated steps per second of one bridge (each configuration, shear-balance method and linear
   path, paper mesh) and bridge-steps per second of ``fpb_env.sim.batch.BatchStepper`` for
   N = 1, 16, 256, 1024 bridges, 4 steps per call.
   "biaxial" (``--skip biaxial``; :mod:`fpb_env.bench.biaxial`): the bidirectional bridge's
   ``Stepper2D``, ``simulate_2d`` and ``BatchStepper2D`` (N = 8, 64) beside the 1-D ones on the
   same longitudinal bridge and record, and the ratio 2-D / 1-D (the goal: >= 0.4).
2. Accuracy against cost: the peak error (max over the Table II keys of |ours/ref - 1|) against the
   independent event-driven reference (:mod:`fpb_env.analysis.reference`) for dt = 0.02 ... 0.001 s, for
   our exact method and for the regularised Newmark baseline (``fpb_env.sim.newmark``) at the same dt,
   with the wall time of each run.
3. OpenSees (openseespy, optional: ``pip install "openseespy>=3.7.1.2,<3.8"``) on the same
   bridge, record and dt: wall-time ratio and peak differences, plus checks of its mass matrix,
   periods, UniformExcitation and bearing load. Modelling choices (:mod:`fpb_env.bench.opensees_model`):
   the ground motion as nodal loads ``E ag(t)`` (our free-DOF ``-M_ff r_f ag``; openseespy 3.7.1's
   UniformExcitation applies twice the inertia load of elements with ``-mass``, consistent or
   lumped, measured here as a factor 2.00 against the complete ``-M r ag``); damping
   ``rayleigh 0 0 beta 0`` (initial stiffness) on the beams and the pendulum spring (zeroLength
   ``-doRayleigh 1``) but not on the flatSliderBearing, whose stiff elastic branch would otherwise
   become a dashpot ``beta kInit`` in parallel with the slider; the normal load N = W_i applied
   on a slider node, not from self-weight. Then (3b, skipped with ``--skip opensees-nonlinear``)
   the paper's bridge with bilinear pier hinges and VelPressureDep bearings, without and with
   vertical input, on the three paper records and three FEMA P695 far-field records
   (:mod:`fpb_env.bench.opensees_cases`; the OpenSees model in
   :mod:`fpb_env.bench.opensees_nonlinear`): peak pier shear, sliding, ductility, residuals, their
   deviations and the wall-time ratio, every case's largest deviation in the JSON.
4. Env steps per second for N = 1, 16, 256, 1024 through ``gymnasium.make_vec`` (the native
   vector env) and through the SB3 adapter (:mod:`fpb_env.bench.vec_env`'s timings).
5. Viaduct scaling: step cost against n_dof and the number of bearings q, modal and full paths.

``--cold`` runs only the cold-start table instead (:mod:`fpb_env.bench.cold`): the first
``fpb-env compare``, ``fpb_env.simulate``, env reset+step and ``make_vec`` reset+step, each in a
fresh process on an empty numba cache, then warm; ``--cold-rows`` picks rows (``tests``, the
README's test command, only on request), ``--source DIR`` measures another checkout.

Wall-clock timings are best of ``--repeat`` runs; the machine (2 cores) may be shared, so the load
average is recorded:

    fpb-env bench [--quick] [--out bench.json] [--repeat 5] [--ref-cache refs.json]
        [--skip opensees,viaduct,...]
    fpb-env bench --cold [--cold-rows compare,simulate,env,make_vec,tests] [--source DIR]
        [--no-warm] [--out cold.json]

``--quick`` (seconds, for the smoke test): short records, Kobe isolated only over the first 15 s
in section 2, fewer sizes. The records are the ones shipped with the package (the paper's Kobe JMA
N-S, El Centro N-S applied at 0.01 s as the paper did, Mexico SCT1 E-W); with ``--records DIR``, a
file of DIR replaces the shipped record of the same name. Relative paths are relative to the
current directory, as for every command.
"""

from .run import main

__all__ = ["main"]

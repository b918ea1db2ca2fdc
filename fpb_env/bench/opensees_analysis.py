"""The OpenSees analysis steps that the 2-D builders (:mod:`fpb_env.bench.opensees_model`,
:mod:`fpb_env.bench.opensees_nonlinear`; ndm 2, ndf 3, Y up) and the 3-D one
(:mod:`fpb_env.bench.opensees_3d`, :mod:`fpb_env.bench.opensees_rigid_mass`; ndm 3, ndf 6, Z up)
share: the static normal-load step, the transient analysis set-up and OpenSees' assembled mass
matrix. Units SI. Needs openseespy (``pip install "openseespy>=3.7.1.2,<3.8"``).
"""

from __future__ import annotations

import numpy as np

TOL = 1e-10  # [m] NormDispIncr of the transient


def static_loads(ops, loads: dict[int, float], what: str = "static gravity step") -> None:
    """The static step: -W [N] down on each node of ``loads`` (``{node: W}``; down is -Y in a 2-D
    model, -Z in a 3-D one), then the loads stay constant and the time is 0; RuntimeError naming
    ``what`` if the step does not converge."""
    ndf = ops.getNDF()[0]
    up = {3: 1, 6: 2}[ndf]  # the vertical DOF: Y of ndf 3 (ux, uy, rz), Z of ndf 6
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for node, w in loads.items():
        v = [0.0] * ndf
        v[up] = -float(w)
        ops.load(node, *v)
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-12, 20)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    if ops.analyze(1) != 0:
        raise RuntimeError(f"OpenSees {what} failed")
    ops.loadConst("-time", 0.0)
    ops.wipeAnalysis()


def transient(ops, beta: float = 0.0, tol: float = TOL) -> None:
    """The transient analysis: Newmark average acceleration, Newton, ``NormDispIncr tol`` [m] (50
    iterations), with Rayleigh ``0 0 beta 0`` (betaK0 [s]: the initial stiffness, on the elements
    that opt in) when ``beta > 0``."""
    if beta > 0.0:
        ops.rayleigh(0.0, 0.0, beta, 0.0)
    ops.constraints("Transformation")
    ops.numberer("Plain")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", tol, 50)
    ops.algorithm("Newton")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")


def assembled_mass(ops, constraints: str = "Transformation") -> np.ndarray:
    """OpenSees' assembled mass matrix [kg, kg m, kg m^2] of the current model, by equation number:
    ``GimmeMCK`` with (m, c, k) = (1, 0, 0) puts M into the system matrix. The analysis stays
    defined (an ``eigen`` may follow)."""
    ops.constraints(constraints)
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.test("NormDispIncr", 1e-12, 10)
    ops.algorithm("Linear")
    ops.integrator("GimmeMCK", 1.0, 0.0, 0.0)
    ops.analysis("Transient")
    ops.analyze(1, 0.0)
    A = np.array(ops.printA("-ret"))
    return A.reshape(int(round(np.sqrt(A.size))), -1)

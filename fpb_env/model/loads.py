"""Static loads of the bridge: the deck's vertical reactions and the bearings' normal loads W_i [N]."""

from __future__ import annotations

import numpy as np

from .bridge import BridgeSpec
from .elements import beam_uniform_load


def static_deck_reactions(spec: BridgeSpec) -> np.ndarray:
    """Vertical reactions [N] of the deck under its own weight (weight ratio included), as a
    continuous beam on rigid supports at the abutments and piers; returns the pier reactions."""
    n_e = spec.elements_per_span
    lengths = [s / n_e for s in spec.spans for _ in range(n_e)]
    n_nodes = len(lengths) + 1
    K = np.zeros((2 * n_nodes, 2 * n_nodes))
    f = np.zeros(2 * n_nodes)
    w = -spec.weight_ratio * spec.deck.density * spec.deck.area * spec.gravity
    EI = spec.deck.elastic_modulus * spec.deck.inertia
    for e, L in enumerate(lengths):
        b = EI / L**3
        k = b * np.array(
            [
                [12, 6 * L, -12, 6 * L],
                [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                [-12, -6 * L, 12, -6 * L],
                [6 * L, 2 * L**2, -6 * L, 4 * L**2],
            ]
        )
        idx = np.arange(2 * e, 2 * e + 4)
        K[np.ix_(idx, idx)] += k
        f[idx] += beam_uniform_load(w, L)
    supports = [2 * (i * n_e) for i in range(len(spec.spans) + 1)]
    free = np.setdiff1d(np.arange(2 * n_nodes), supports)
    u = np.zeros(2 * n_nodes)
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    reactions = K[supports] @ u - f[supports]
    return reactions[1:-1]


def bearing_loads(spec: BridgeSpec) -> np.ndarray:
    """Normal load W_i of each pier's bearing [N], the weight ratio applied as the spec says."""
    static = None
    loads = []
    for i, b in enumerate(spec.bearings):
        if b.vertical_load is None:
            if static is None:
                static = static_deck_reactions(spec)
            w = static[i] if spec.scale_bearing_loads else static[i] / spec.weight_ratio
        else:
            w = b.vertical_load * (spec.weight_ratio if spec.scale_bearing_loads else 1.0)
        loads.append(float(w))
    return np.array(loads)

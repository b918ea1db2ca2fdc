"""Simulation: the exact discrete state space (eq. 15), the steppers and ``simulate()``, results,
energy, and the regularised Newmark baseline.
"""

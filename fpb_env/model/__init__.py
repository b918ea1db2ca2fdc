"""The bridge model: specs and presets, friction laws, elements, assembly of M, C, K, modal analysis.

SI units (m, s, kg, N). Data flows spec -> assembly -> state space (``fpb_env.sim``).
"""

"""Analysis: performance indices J1-J10 (``metrics``) and the reproduction of the paper.
"""

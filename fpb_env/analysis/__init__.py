"""Analysis: the indices J1-J10 (``metrics``), the paper's reproduction and the reference solver.

``metrics``: performance indices and the score; ``paper`` (re-exporting ``table2``,
``findings``, ``studies`` and ``report``): the reproduction of Wang, Chung & Liao (1998);
``reference``: the independent event-driven reference solver (numpy and scipy only).
"""

"""Ground motions: the record container, record files, synthetic motions, suites, response spectra.

Accelerations in m/s^2 inside; g only at I/O (``pga_g``).
"""

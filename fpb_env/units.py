"""Unit constants and conversions.

Unit contract: everything inside fpb_env is SI (m, s, kg, N, rad). Other units appear only at
input/output, always with a suffix in the name (``pga_g``, ``disp_cm``, ``shear_kN``).
"""

from __future__ import annotations

STANDARD_GRAVITY = 9.80665  # [m/s^2], 1 g as used by strong-motion records (980.665 gal)
CM = 0.01  # [m]
KN = 1000.0  # [N]

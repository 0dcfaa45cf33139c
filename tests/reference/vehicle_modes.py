"""Reference values for tests/suite/mechanical.rs and tests/suite/vehicle.rs.

Independent of the crate: the modes of the paper's two-mass vehicle from the roots of the
characteristic polynomial det(M s^2 + C s + K) = 0 (numpy.roots), and the stationary covariance
of the vehicle on the model-F ORE B176 filter at constant speed from scipy's Lyapunov solver
(cross-checks MODEL.md's frequency-domain values).
Run: python3 tests/reference/vehicle_modes.py
"""
import numpy as np
from numpy.polynomial import polynomial as P
from scipy.linalg import solve_continuous_lyapunov

m1, m2, k1, b1, k2, b2 = 3000.0, 13000.0, 3.0e6, 1.2e5, 1.5e6, 1.0e5
# det [[m1 s^2 + (b1+b2) s + k1+k2, -(b2 s + k2)], [-(b2 s + k2), m2 s^2 + b2 s + k2]]
d11 = [k1 + k2, b1 + b2, m1]
d22 = [k2, b2, m2]
d12 = [-k2, -b2]
poly = P.polysub(P.polymul(d11, d22), P.polymul(d12, d12))
roots = np.roots(poly[::-1])
for r in sorted([r for r in roots if r.imag >= 0], key=abs):
    print(f"mode: f = {abs(r) / (2 * np.pi):.15e} Hz, zeta = {-r.real / abs(r):.15e}, "
          f"lambda = {r.real:.15e} {r.imag:+.15e}i")

A_ore, a, b = 4.032e-7, 0.0206, 0.8246
v = 100 / 3.6
A = np.zeros((6, 6))
A[0, 2] = 1
A[1, 3] = 1
A[2, :] = [-(k1 + k2) / m1, k2 / m1, -(b1 + b2) / m1, b2 / m1, k1 / m1, b1 / m1]
A[3, :] = [k2 / m2, -k2 / m2, b2 / m2, -b2 / m2, 0, 0]
A[4, 5] = 1
A[5, 4] = -a * b * v**2
A[5, 5] = -(a + b) * v
B = np.array([0, 0, 0, 0, 0, v**1.5]).reshape(6, 1)
W = 2 * np.pi * A_ore * b**2
K = solve_continuous_lyapunov(A, -W * B @ B.T)
s = np.sqrt(np.diag(K))
acc = np.sqrt([A[i] @ K @ A[i] for i in (2, 3)])
print("std x1, x2, x1', x2', u, u':", " ".join(f"{x:.13e}" for x in s[[0, 1, 2, 3, 4, 5]]))
print("std x1'', x2'':", " ".join(f"{x:.13e}" for x in acc))

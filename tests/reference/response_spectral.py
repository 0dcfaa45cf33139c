"""Independent reference values for tests/suite/response.rs (spectral moments, PSD, extremes).

Spectral moments are integrals of the one-sided PSD G(w) = 2 S(w),
S(w) = |c (iwI - A)^-1 B|^2 W / (2 pi), by adaptive quadrature (scipy.integrate.quad);
the extreme-value moments integrate 1 - F(b) for the stationary Poisson double barrier.
Run: python3 tests/reference/response_spectral.py
"""
import numpy as np
from scipy.integrate import quad

PI = np.pi


def psd(a, b, w, c, om):
    n = a.shape[0]
    h = np.atleast_2d(c) @ np.linalg.solve(1j * om * np.eye(n) - a, b)
    return float(np.real((h @ w @ h.conj().T)[0, 0])) / (2 * PI)


def moment(a, b, w, c, j, peaks):
    f = lambda om: 2 * om**j * psd(a, b, w, c, om)
    top = 40 * max(peaks)
    pts = sorted(set(peaks))
    v, _ = quad(f, 0, top, points=pts, limit=2000, epsabs=0, epsrel=1e-13)
    t, _ = quad(f, top, np.inf, limit=2000, epsabs=0, epsrel=1e-13)
    return v + t


def report(name, a, b, w, c, orders, peaks):
    vals = [moment(a, b, w, np.atleast_2d(c), j, peaks) for j in orders]
    print(name, " ".join(f"l{j}={v:.15e}" for j, v in zip(orders, vals)))


# SDOF x'' + 2 z wn x' + wn^2 x = w, W = 2 pi S0.
wn, z, s0 = 2.0, 0.05, 1.0
a1 = np.array([[0, 1], [-wn**2, -2 * z * wn]])
b1 = np.array([[0.0], [1.0]])
W = np.array([[2 * PI * s0]])
report("sdof", a1, b1, W, [1.0, 0.0], [0, 1, 2], [wn])
l0 = PI * s0 / (2 * z * wn**3)
l1 = l0 * wn / np.sqrt(1 - z * z) * (1 - 2 / PI * np.arctan(z / np.sqrt(1 - z * z)))
print(f"sdof closed form l0={l0:.15e} l1={l1:.15e}")
print(f"sdof psd(1.7)={psd(a1, b1, W, np.array([[1.0, 0.0]]), 1.7):.15e}")

# SDOF driven by a first-order low-pass filtered noise: states [x, v, g], g' = -p g + w.
p = 3.0
a3 = np.array([[0, 1, 0], [-wn**2, -2 * z * wn, 1], [0, 0, -p]])
b3 = np.array([[0.0], [0.0], [1.0]])
report("filtered x", a3, b3, W, [1.0, 0.0, 0.0], [0, 1, 2, 4], [wn])
report("filtered x+0.3v", a3, b3, W, [1.0, 0.3, 0.0], [0, 1, 2], [wn])

# Two masses (m1 = 1, m2 = 0.5; k1 = 10 ground-m1, k2 = 4 m1-m2; c1 = 0.2, c2 = 0.1), a
# filtered force on m1: states [x1, x2, v1, v2, g].
m1, m2, k1, k2, c1, c2 = 1.0, 0.5, 10.0, 4.0, 0.2, 0.1
M = np.diag([m1, m2])
K = np.array([[k1 + k2, -k2], [-k2, k2]])
C = np.array([[c1 + c2, -c2], [-c2, c2]])
Mi = np.linalg.inv(M)
a5 = np.zeros((5, 5))
a5[0:2, 2:4] = np.eye(2)
a5[2:4, 0:2] = -Mi @ K
a5[2:4, 2:4] = -Mi @ C
a5[2, 4] = 1.0 / m1
a5[4, 4] = -p
b5 = np.array([[0.0], [0.0], [0.0], [0.0], [1.0]])
eig = np.linalg.eigvals(a5)
peaks = sorted(abs(e.imag) for e in eig if abs(e.imag) > 0)
report("two-mass x2-x1", a5, b5, W, [-1.0, 1.0, 0.0, 0.0, 0.0], [0, 1, 2, 4], peaks)

# Largest |x| over T for the stationary Poisson double barrier, sigma = 1, nu0+ = 1/pi:
# F(b) = exp(-2 nu0+ T exp(-b^2/2)).
T, nu0 = 500.0, 1 / PI
F = lambda bb: np.exp(-2 * nu0 * T * np.exp(-bb * bb / 2))
e1, _ = quad(lambda bb: 1 - F(bb), 0, 20, limit=500, epsabs=1e-13, epsrel=1e-12)
e2, _ = quad(lambda bb: 2 * bb * (1 - F(bb)), 0, 20, limit=500, epsabs=1e-13, epsrel=1e-12)
print(f"extreme poisson mean={e1:.15e} std={np.sqrt(e2 - e1 * e1):.15e}")

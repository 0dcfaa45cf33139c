"""Independent reference for the Wk-weighted body acceleration of the quarter car in
tests/suite/quarter_car.rs (same car and class-C road as tests/reference/quarter_car.py, constant
speed v, stationary).

Wk is written here from ISO 2631-1 (Annex A) as one rational function, not from the crate's
second-order sections: H(p) = K H_h H_l H_t H_s with
  H_h = p^2 / (p^2 + w1 p/Q1 + w1^2)           (high pass, f1 = 0.4 Hz, Q1 = 1/sqrt 2)
  H_l = w2^2 / (p^2 + w2 p/Q2 + w2^2)          (low pass, f2 = 100 Hz, Q2 = 1/sqrt 2)
  H_t = (p + w3) w4^2 / (w3 (p^2 + w4 p/Q4 + w4^2))    (f3 = f4 = 12.5 Hz, Q4 = 0.63)
  H_s = (p^2 + w5 p/Q5 + w5^2) / (p^2 + w6 p/Q6 + w6^2) (f5 = 2.37, f6 = 3.35 Hz, Q5 = Q6 = 0.91)
K = 1. The script first checks |Wk| against the check values 0.4182 / 0.4825 / 0.5314 /
0.9672 / 1.0544 / 0.7687 / 0.1324 at 0.5 / 1 / 2 / 4 / 6.3 / 16 / 80 Hz.

Two answers per speed: the stationary Lyapunov solution of the car + road + Wk cascade
(each of the four factors realised by scipy.signal.tf2ss and cascaded, driven by the body
acceleration C_acc x, which has no direct noise term; one tf2ss of the whole eighth-order
polynomial is too ill-conditioned for the Lyapunov solver), and a quadrature of
|Wk(f)|^2 |H_acc(f)|^2 G_t(f) over f. Printed: v, sigma(a_w) [m/s^2], relative difference.

Run: python3 tests/reference/quarter_car_wk.py > tests/reference/quarter_car_wk.txt
"""
import numpy as np
from numpy.polynomial import polynomial as P
from scipy.integrate import quad
from scipy.linalg import solve_continuous_lyapunov
from scipy.signal import tf2ss

mb, mw, ks, cs, kt = 400.0, 40.0, 20e3, 1.5e3, 180e3
g0, n0, nc = 256e-6, 0.1, 0.011
kappa = g0 * n0**2

tau = 2 * np.pi
w1, w2, w3, w4, w5, w6 = (tau * f for f in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
q1 = q2 = 1 / np.sqrt(2)
q4, q5, q6 = 0.63, 0.91, 0.91
# The four factors (numerator, denominator) in descending powers of p.
factors = [
    ([1.0, 0.0, 0.0], [1.0, w1 / q1, w1**2]),
    ([w2**2], [1.0, w2 / q2, w2**2]),
    (list(np.array([1.0, w3]) * w4**2 / w3), [1.0, w4 / q4, w4**2]),
    ([1.0, w5 / q5, w5**2], [1.0, w6 / q6, w6**2]),
]
num, den = [1.0], [1.0]
for n_, d_ in factors:
    num, den = np.polymul(num, n_), np.polymul(den, d_)


def wk(f):
    p = 2j * np.pi * f
    return np.polyval(num, p) / np.polyval(den, p)


for f, ref in zip([0.5, 1, 2, 4, 6.3, 16, 80], [0.4182, 0.4825, 0.5314, 0.9672, 1.0544, 0.7687, 0.1324]):
    assert abs(abs(wk(f)) - ref) < 6e-5, (f, abs(wk(f)), ref)


def car(v):
    a = 2 * np.pi * v * nc
    b = np.sqrt(2 * np.pi**2 * kappa * v)
    A = np.zeros((5, 5))
    A[0, 2] = A[1, 3] = 1.0
    A[2, :] = [-ks / mb, ks / mb, -cs / mb, cs / mb, 0.0]
    A[3, :] = [ks / mw, -(ks + kt) / mw, cs / mw, -cs / mw, kt / mw]
    A[4, 4] = -a
    B = np.zeros((5, 1))
    B[4, 0] = b
    return A, B


def lyap_aw(v):
    A, B = car(v)
    # Cascade: the running system (Af, Bf) with output row Cf (and no direct noise term)
    # feeds the next factor x' = Aw x + Bw (Cf y), y_out = Cw x + Dw (Cf y).
    Af, Bf, Cf = A, B, A[2:3, :]
    for n_, d_ in factors:
        Aw, Bw, Cw, Dw = tf2ss(n_, d_)
        n, m = Af.shape[0], Aw.shape[0]
        An = np.zeros((n + m, n + m))
        An[:n, :n] = Af
        An[n:, :n] = Bw @ Cf
        An[n:, n:] = Aw
        Bf = np.vstack([Bf, np.zeros((m, 1))])
        Cf = np.hstack([Dw @ Cf, Cw])
        Af = An
    Pm = solve_continuous_lyapunov(Af, -Bf @ Bf.T)
    return float(np.sqrt((Cf @ Pm @ Cf.T)[0, 0]))


def quad_aw(v):
    M = np.diag([mb, mw])
    Cm = np.array([[cs, -cs], [-cs, cs]])
    K = np.array([[ks, -ks], [-ks, ks + kt]])
    F0 = np.array([0.0, kt])

    def integrand(f):
        w = 2 * np.pi * f
        q = np.linalg.solve(-w * w * M + 1j * w * Cm + K, F0)
        gt = kappa * v / (f * f + (v * nc) ** 2)
        return abs(wk(f) * (-w * w * q[0])) ** 2 * gt

    edges = [0.0, 0.01, 0.1, 0.3, 0.5, 1.0, 2.0, 3.0, 5.0, 9.0, 13.0, 30.0, 100.0, 300.0, 1e3, 1e4]
    val = sum(quad(integrand, lo, hi, limit=400, epsabs=0, epsrel=1e-12)[0] for lo, hi in zip(edges[:-1], edges[1:]))
    val += quad(integrand, 1e4, np.inf, limit=400)[0]
    return float(np.sqrt(val))


print("# v_m_s  wk_weighted_acceleration_m_s2   (Lyapunov; quadrature agrees to rel_diff)")
for v in [10.0, 20.0, 30.0]:
    s = lyap_aw(v)
    q = quad_aw(v)
    print(f"{v:.1f} {s:.15e}  rel_diff {abs(q / s - 1):.1e}")

"""Independent reference for tests/suite/quarter_car.rs: the quarter car (400/40 kg, 20 kN/m,
1.5 kN s/m, tyre 180 kN/m, no tyre damping) on an ISO 8608 class-C road (G_d(n0) = 256e-6 m^3
at n0 = 0.1 cycle/m, w = 2, one-sided, cut-on n_c = 0.011 cycle/m) at constant speed v.

The road is derived here from its temporal density, not from the crate's conventions:
G(n) = kappa / (n^2 + n_c^2), kappa = G_d(n0) n0^2 (one-sided, cycle/m). At speed v the
one-sided density in Hz is G_t(f) = kappa v / (f^2 + (v n_c)^2). The process
du/dt = -a u + b w(t), E[w(t) w(s)] = delta(t - s), has G_t(f) = 2 b^2 / ((2 pi f)^2 + a^2),
so a = 2 pi v n_c and b^2 = 2 pi^2 kappa v.

Two independent answers for each speed: the stationary Lyapunov solution
(scipy.linalg.solve_continuous_lyapunov) and a quadrature of |H(f)|^2 G_t(f) over f (the
frequency response of the car to u). Outputs: body acceleration (m/s^2), suspension travel
x_b - x_w (m), dynamic tyre load k_t (u - x_w) (N), road u (m).

Run: python3 tests/reference/quarter_car.py > tests/reference/quarter_car.txt
"""
import numpy as np
from scipy.integrate import quad
from scipy.linalg import solve_continuous_lyapunov

mb, mw, ks, cs, kt = 400.0, 40.0, 20e3, 1.5e3, 180e3
g0, n0, nc = 256e-6, 0.1, 0.011
kappa = g0 * n0**2


def model(v):
    a = 2 * np.pi * v * nc
    b = np.sqrt(2 * np.pi**2 * kappa * v)
    # state [xb, xw, vb, vw, u]
    A = np.zeros((5, 5))
    A[0, 2] = A[1, 3] = 1.0
    A[2, :] = [-ks / mb, ks / mb, -cs / mb, cs / mb, 0.0]
    A[3, :] = [ks / mw, -(ks + kt) / mw, cs / mw, -cs / mw, kt / mw]
    A[4, 4] = -a
    B = np.zeros((5, 1))
    B[4, 0] = b
    C = np.array([
        A[2, :],
        [1.0, -1.0, 0, 0, 0],
        [0, -kt, 0, 0, kt],
        [0, 0, 0, 0, 1.0],
    ])
    return A, B, C, a, b


def lyap_std(v):
    A, B, C, _, _ = model(v)
    P = solve_continuous_lyapunov(A, -B @ B.T)
    return np.sqrt(np.diag(C @ P @ C.T))


def quad_std(v):
    # Car alone: M q'' + C q' + K q = F0 u, q = [xb, xw].
    M = np.diag([mb, mw])
    Cm = np.array([[cs, -cs], [-cs, cs]])
    K = np.array([[ks, -ks], [-ks, ks + kt]])
    F0 = np.array([0.0, kt])
    Gt = lambda f: kappa * v / (f * f + (v * nc) ** 2)

    def h(f):
        w = 2 * np.pi * f
        q = np.linalg.solve(-w * w * M + 1j * w * Cm + K, F0)
        return np.array([-w * w * q[0], q[0] - q[1], kt * (1 - q[1]), 1.0])

    out = []
    for k in range(4):
        integrand = lambda f: abs(h(f)[k]) ** 2 * Gt(f)
        pts = [v * nc, 1.1, 11.0]
        val = 0.0
        edges = [0.0, 0.01, 0.1, 0.5, 1.0, 2.0, 5.0, 9.0, 13.0, 30.0, 100.0, 1e3, 1e4]
        for lo, hi in zip(edges[:-1], edges[1:]):
            val += quad(integrand, lo, hi, limit=400, epsabs=0, epsrel=1e-12)[0]
        val += quad(integrand, 1e4, np.inf, limit=400)[0]
        out.append(np.sqrt(val))
    return np.array(out)


print("# v_m_s  body_acc_m_s2  travel_m  tyre_load_N  road_m   (Lyapunov; quadrature agrees to rel_diff)")
for v in [10.0, 20.0, 30.0]:
    s = lyap_std(v)
    q = quad_std(v)
    print(f"{v:.1f} " + " ".join(f"{x:.15e}" for x in s) + f"  rel_diff {np.max(np.abs(q / s - 1)):.1e}")

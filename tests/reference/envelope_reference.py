"""Independent reference values of the non-stationary first spectral moment lambda_1(t) from
rest, for tests/suite/response_envelope.rs (pre-envelope covariance C(t) = E[y y~^T],
Di Paola & Petrucci 1990):

    C' = A C + C A^T + D(t),
    D(t) = (1/pi) int_0^t [Phi(t,s) B(s) W B(t)^T - B(t) W B(s)^T Phi(t,s)^T] / (t - s) ds,
    lambda_1(t) = c C(t) d1(t)^T,  d1 = c A(t)  (c constant).

1. Time-invariant systems, closed form with exponential integrals. With A = V diag(l) V^-1,
   N = V^-1 Q V^-T and E(z) = int_0^z (e^x - 1)/x dx = -E1(-z) - gamma - log(-z),
       D(t) = (1/pi) [V diag(E(l_i t)) V^-1 Q - transpose],
       C(t) = (1/pi) [X - X^T],   X = V [N_ij J(l_i, l_j, t)] V^T,
       J(a, b, t) = int_0^t e^{mu (t-s)} E(a s) ds
                  = (-E(a t) + e^{mu t} [E(-b t) - E(-mu t)]) / mu,   mu = a + b,
   evaluated with mpmath at 40 digits.
2. A time-varying oscillator (no exponential sum, no ODE for C): Phi(t, 0) by an
   adaptive Runge-Kutta integration (rtol 1e-13), Phi(t, s) = Phi(t, 0) Phi(s, 0)^-1, the
   memory integral D(s) and C(t) = int_0^t Phi(t,s) D(s) Phi(t,s)^T ds both by composite
   Gauss-Legendre quadrature (the integrand of D is smooth: g(tau)/tau -> g'(0)).

Run: python3 tests/reference/envelope_reference.py  (numpy, scipy, mpmath)
"""
import numpy as np
import mpmath as mp
from scipy.integrate import solve_ivp

mp.mp.dps = 40
PI = np.pi


def E(z):
    z = mp.mpc(z)
    if abs(z) < 1:
        return mp.nsum(lambda k: z**k / (k * mp.factorial(k)), [1, mp.inf])
    return -mp.e1(-z) - mp.euler - mp.log(-z)


def closed_form_c(a, q, t):
    lam, v = mp.eig(mp.matrix(a.tolist()))
    n = a.shape[0]
    V = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            V[i, j] = v[i, j]
    Vi = V**-1
    Q = mp.matrix(q.tolist())
    N = Vi * Q * Vi.T
    inner = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            mu = lam[i] + lam[j]
            J = (-E(lam[i] * t) + mp.exp(mu * t) * (E(-lam[j] * t) - E(-mu * t))) / mu
            inner[i, j] = N[i, j] * J
    X = V * inner * V.T
    C = (X - X.T) / mp.pi
    return np.array([[float(mp.re(C[i, j])) for j in range(n)] for i in range(n)])


def lambda1(C, c, a):
    return float(c @ C @ (c @ a))


# --- 1. time-invariant, closed form -----------------------------------------------------
WN, ZETA, S0 = 2.0, 0.05, 1.0
W = 2 * PI * S0
a1 = np.array([[0.0, 1.0], [-WN * WN, -2 * ZETA * WN]])
b1 = np.array([[0.0], [1.0]])
m1, m2, k1, k2, c1, c2, p = 1.0, 0.5, 10.0, 4.0, 0.2, 0.1, 3.0
a5 = np.zeros((5, 5))
a5[0, 2] = a5[1, 3] = 1.0
a5[2, 0], a5[2, 1], a5[2, 2], a5[2, 3] = -(k1 + k2) / m1, k2 / m1, -(c1 + c2) / m1, c2 / m1
a5[3, 0], a5[3, 1], a5[3, 2], a5[3, 3] = k2 / m2, -k2 / m2, c2 / m2, -c2 / m2
a5[2, 4], a5[4, 4] = 1.0 / m1, -p
b5 = np.zeros((5, 1))
b5[4, 0] = 1.0
cases = [
    ("sdof", a1, b1, np.array([1.0, 0.0])),
    ("two_mass", a5, b5, np.array([-1.0, 1.0, 0.0, 0.0, 0.0])),
]
times = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0]
for name, a, b, c in cases:
    q = W * b @ b.T
    vals = [lambda1(closed_form_c(a, q, t), c, a) for t in times]
    print(f"closed {name} " + " ".join(f"({t}, {v:.15e})" for t, v in zip(times, vals)))


# --- 2. time-varying oscillator, direct quadrature --------------------------------------
def omega(t):
    return WN * (1 + 0.3 * np.sin(0.7 * t))


def a_of(t):
    w = omega(t)
    return np.array([[0.0, 1.0], [-w * w, -2 * ZETA * w]])


def b_of(t):
    return np.array([[0.0], [1.0 + 0.2 * np.cos(0.9 * t)]])


T = 10.0
sol = solve_ivp(
    lambda t, x: (a_of(t) @ x.reshape(2, 2)).ravel(),
    (0, T),
    np.eye(2).ravel(),
    method="DOP853",
    rtol=1e-13,
    atol=1e-15,
    dense_output=True,
)


def phi0(t):
    return sol.sol(t).reshape(2, 2)


xg, wg = np.polynomial.legendre.leggauss(12)


def nodes(lo, hi, width):
    m = max(1, int(np.ceil((hi - lo) / width)))
    e = np.linspace(lo, hi, m + 1)
    s = (0.5 * (e[1:] - e[:-1])[:, None] * (xg[None, :] + 1) + e[:-1, None]).ravel()
    w = (0.5 * (e[1:] - e[:-1])[:, None] * wg[None, :]).ravel()
    return s, w


def phi0_many(ts):
    return sol.sol(np.asarray(ts)).T.reshape(-1, 2, 2)


def b_many(ts):
    ts = np.asarray(ts)
    out = np.zeros((ts.size, 2, 1))
    out[:, 1, 0] = 1.0 + 0.2 * np.cos(0.9 * ts)
    return out


def memory(s):
    """D(s) by quadrature over r in [0, s]."""
    r, w = nodes(0.0, s, 0.02)
    ps = phi0(s)
    bs = b_of(s)
    f = ps[None] @ np.linalg.inv(phi0_many(r)) @ b_many(r) * W @ bs.T[None]
    g = (f - np.transpose(f, (0, 2, 1))) * (w / (s - r))[:, None, None]
    return g.sum(axis=0) / PI


tv_times = [1.0, 2.0, 5.0, 10.0]
s_all, w_all = nodes(0.0, T, 0.05)
d_all = [memory(s) for s in s_all]
out = []
for t in tv_times:
    c_t = np.zeros((2, 2))
    pt = phi0(t)
    keep = s_all < t
    f = pt[None] @ np.linalg.inv(phi0_many(s_all[keep]))
    dd = np.array(d_all)[keep]
    c_t = (f @ dd @ np.transpose(f, (0, 2, 1)) * w_all[keep][:, None, None]).sum(axis=0)
    out.append(c_t[0, 1])  # c = [1, 0], d1 = c A = [0, 1]
print("varying sdof " + " ".join(f"({t}, {v:.15e})" for t, v in zip(tv_times, out)))

"""Independent reference for tests/suite/excitation.rs: drift of Var(u) in the frozen-speed model F.

Model F for ORE B176 (a = 0.0206, b = 0.8246 rad/m), state [u, u'] in time:
    A(t) = [[0, 1], [-a b v^2, -(a+b) v]],  B(t) = [0, v^(3/2)],  W = 2 pi A_v b^2 (two-sided).
Started from its stationary covariance at v(0), K' = A K + K A^T + B W B^T is integrated
with scipy's DOP853 at tight tolerances; printed: max_t |Var u(t) / Var u(0) - 1| and
Var u(T) / Var u(0) - 1 for the paper's speed v(t) = v0 (1 + 0.4 sin(pi t / 120)) on [0, 120] s
and for the fast profile v0 (1 + 0.4 sin(pi t / 2.5)) on [0, 10] s.
Run: python3 tests/reference/excitation_model_f_drift.py
"""
import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_lyapunov

a, b, A_v = 0.0206, 0.8246, 4.032e-7
W = 2 * np.pi * A_v * b * b
v0 = 100 / 3.6


def mats(v):
    A = np.array([[0.0, 1.0], [-a * b * v * v, -(a + b) * v]])
    B = np.array([[0.0], [v ** 1.5]])
    return A, B


def run(T_half, t_end):
    speed = lambda t: v0 * (1 + 0.4 * np.sin(np.pi * t / T_half))
    A0, B0 = mats(speed(0.0))
    K0 = solve_continuous_lyapunov(A0, -W * B0 @ B0.T)

    def rhs(t, k):
        K = k.reshape(2, 2)
        A, B = mats(speed(t))
        return (A @ K + K @ A.T + W * B @ B.T).ravel()

    ts = np.linspace(0, t_end, 20001)
    sol = solve_ivp(rhs, (0, t_end), K0.ravel(), method="DOP853", rtol=1e-12, atol=1e-20, t_eval=ts)
    var = sol.y[0]
    return np.max(np.abs(var / var[0] - 1)), var[-1] / var[0] - 1


for name, T_half, t_end in [("paper", 120.0, 120.0), ("fast", 2.5, 10.0)]:
    mx, end = run(T_half, t_end)
    print(f"{name}: max drift {mx:.12e}, end drift {end:.12e}")

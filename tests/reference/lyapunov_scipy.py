"""Reference values for tests/suite/lyapunov.rs from SciPy.

    python3 tests/reference/lyapunov_scipy.py

Prints the solutions with 17 significant digits, row by row, for
  * solve_continuous_lyapunov(A, -Q):  A X + X Aᵀ + Q = 0  (4×4, one complex pair)
  * solve_sylvester(A, B, C):          A X + X B = C        (4×3)
"""
import numpy as np
import scipy
from scipy.linalg import solve_continuous_lyapunov, solve_sylvester

A = np.array([
    [-1.0, 2.0, 0.5, 0.0],
    [-3.0, -0.5, 0.0, 1.0],
    [0.25, 0.0, -2.0, 0.75],
    [0.0, -1.5, 0.5, -4.0],
])
Q = np.array([
    [2.0, 0.5, 0.0, 0.1],
    [0.5, 1.0, 0.2, 0.0],
    [0.0, 0.2, 3.0, -0.4],
    [0.1, 0.0, -0.4, 0.5],
])
B = np.array([
    [0.5, 1.0, 0.0],
    [-2.0, 0.5, 0.3],
    [0.0, 0.1, 3.0],
])
C = np.array([
    [1.0, 2.0, 3.0],
    [-1.0, 0.5, 0.0],
    [0.25, -0.75, 1.5],
    [2.0, 0.0, -1.0],
])


def show(name, x):
    print(f"{name} =")
    for row in x:
        print("    [" + ", ".join(f"{v:.17e}" for v in row) + "],")


print(f"scipy {scipy.__version__}")
show("X_lyap", solve_continuous_lyapunov(A, -Q))
show("X_sylv", solve_sylvester(A, B, C))

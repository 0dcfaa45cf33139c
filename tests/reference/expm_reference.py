"""Reference values for tests/suite/discretize.rs: SciPy's expm on fixed pseudo-random matrices.

Run: python3 tests/reference/expm_reference.py  (numpy, scipy)
Prints Rust array literals that are pasted into tests/suite/discretize.rs.
"""
import numpy as np
import scipy
from scipy.linalg import expm

rng = np.random.default_rng(20261213)
cases = [(3, 0.5), (5, 2.0), (6, 8.0), (9, 30.0)]
print(f"// scipy {scipy.__version__}, numpy {np.__version__}, seed 20261213")
for k, (n, scale) in enumerate(cases):
    a = np.round(rng.standard_normal((n, n)) * scale, 6)
    e = expm(a)
    def lit(m):
        return "&[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in m) + "]"
    print(f"// case {k}: n = {n}, entries N(0, {scale}^2) rounded to 1e-6")
    print(f"const A{k}: &[[f64; {n}]] = {lit(a)};")
    print(f"const E{k}: &[[f64; {n}]] = {lit(e)};")

# Van Loan block exponential for a 6-state case, computed by SciPy on the full 12x12 matrix.
n = 6
a0 = rng.standard_normal((n, n)) * 3.0
# Shift so that the rightmost eigenvalue has real part -0.5 (stable).
shift = np.max(np.linalg.eigvals(a0).real) + 0.5
a = np.round(a0 - shift * np.eye(n), 6)
assert np.max(np.linalg.eigvals(a).real) < -0.4
b = np.round(rng.standard_normal((n, 2)), 6)
q = b @ b.T
h = 0.37
m = np.zeros((2 * n, 2 * n))
m[:n, :n] = -a
m[:n, n:] = q
m[n:, n:] = a.T
f = expm(m * h)
phi = f[n:, n:].T
qd = phi @ f[:n, n:]
qd = 0.5 * (qd + qd.T)
print("// Van Loan reference: SciPy expm of the full 12x12 block matrix, h = 0.37")
print(f"const VL_A: &[[f64; 6]] = {lit(a)};")
print(f"const VL_B: &[[f64; 2]] = {lit(b)};")
print(f"const VL_PHI: &[[f64; 6]] = {lit(phi)};")
print(f"const VL_QD: &[[f64; 6]] = {lit(qd)};")

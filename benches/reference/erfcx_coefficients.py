"""Chebyshev coefficients of the scaled complementary error function erfcx(x) = e^{x^2} erfc(x)
used by `src/response/special.rs`, and reference values for its tests (mpmath, 40 digits).

- x in [i/2, (i+1)/2), i = 0..7: erfcx(x) = sum_j a_j T_j(s), s = 4 (x - i/2) - 1;
- x >= 4: x erfcx(x) = sum_j a_j T_j(s), s = 32/x^2 - 1 (w = 1/x^2 in (0, 1/16]).

Fifteen coefficients each; the ones left off are below 1e-17 of the function on the interval.
Run: python3 benches/reference/erfcx_coefficients.py
"""
import mpmath as mp

mp.mp.dps = 40
TERMS = 15
NODES = 40


def erfcx(x):
    return mp.exp(x * x) * mp.erfc(x)


def chebyshev(f, a, b):
    xs = [mp.cos(mp.pi * (k + mp.mpf(1) / 2) / NODES) for k in range(NODES)]
    fs = [f((b - a) / 2 * x + (a + b) / 2) for x in xs]
    cs = []
    for j in range(TERMS):
        s = sum(fs[k] * mp.cos(mp.pi * j * (k + mp.mpf(1) / 2) / NODES) for k in range(NODES))
        cs.append(2 * s / NODES)
    cs[0] /= 2
    return cs


def tail(w):
    if w == 0:
        return 1 / mp.sqrt(mp.pi)
    x = 1 / mp.sqrt(w)
    return x * erfcx(x)


def rust(cs):
    return "[" + ", ".join(mp.nstr(c, 17, min_fixed=-1, max_fixed=-1) for c in cs) + "]"


print("const ERFCX_PIECES: [[f64; 15]; 8] = [")
for i in range(8):
    a = mp.mpf(i) / 2
    print("    " + rust(chebyshev(erfcx, a, a + mp.mpf(1) / 2)) + ",")
print("];")
print("const ERFCX_TAIL: [f64; 15] = " + rust(chebyshev(tail, mp.mpf(0), mp.mpf(1) / 16)) + ";")
print("// reference erfc values")
for x in ["-3", "-1.2", "-0.3", "0", "1e-8", "0.1", "0.37", "0.5", "0.99", "1.0", "1.7", "2.2",
          "2.5", "2.9", "3.6", "3.999", "4.0", "4.5", "6.1", "9.0", "13.5", "20.0", "26.0"]:
    v = mp.erfc(mp.mpf(x))
    print(f"    ({x}, {mp.nstr(v, 17, min_fixed=-1, max_fixed=-1)}),")

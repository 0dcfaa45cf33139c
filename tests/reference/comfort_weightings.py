"""Independent reference values for tests/suite/comfort_filters.rs (numpy only).

Evaluates the ISO 2631-1 / ISO 8041 weightings H = K H_h H_l H_t H_s directly from their
defining parameters (ISO 8041 parameter table; Q1 = Q2 = 1/sqrt(2); H_s with DC gain
w5^2/w6^2), Sperling's B_z from its defining formula, compares Wk and Wd with the columns of
ISO 2631-1:1997 Table 3 at the nominal one-third-octave frequencies, and measures the largest
difference between the EN 12299 and ISO 2631-4 Wb over 4-16 Hz.
Output: tests/reference/comfort_weightings.txt
"""
import numpy as np

INF = np.inf


def iso(f, f1, f2, f3, f4, q4, f5, q5, f6, q6, k, q1=2**-0.5, q2=2**-0.5):
    s = 2j * np.pi * f
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    hh = s * s / (s * s + w1 * s / q1 + w1 * w1)
    hl = w2 * w2 / (s * s + w2 * s / q2 + w2 * w2)
    ht = 1.0
    if f4 != INF:
        w4 = 2 * np.pi * f4
        num = 1.0 if f3 == INF else 1 + s / (2 * np.pi * f3)
        ht = num / (1 + s / (q4 * w4) + s * s / w4**2)
    hs = 1.0
    if f5 != INF:
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        hs = (s * s + w5 * s / q5 + w5 * w5) / (s * s + w6 * s / q6 + w6 * w6)
    return k * hh * hl * ht * hs


P = dict(
    Wk=(0.4, 100, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1),
    Wd=(0.4, 100, 2, 2, 0.63, INF, 1, INF, 1, 1),
    Wb_iso=(0.4, 100, 16, 16, 0.55, 2.5, 0.9, 4, 0.95, 1.024),
    Wb_en=(0.4, 100, 16, 16, 0.63, 2.5, 0.8, 4, 0.8, 1.024),
)


def bz(f):
    p = 1j * f  # p = s / 2pi with s = i 2 pi f
    return 0.588 * (1.3824 * p + 0.25 * p * p) / (1 + 1.563 * p + 0.277 * p * p + 0.0368 * p**3)


NOMINAL = [0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8, 1, 1.25, 1.6, 2, 2.5,
           3.15, 4, 5, 6.3, 8, 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80, 100, 125, 160, 200,
           250, 315, 400]
WK = [31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477, 482, 484, 494, 531, 631, 804, 967,
      1039, 1054, 1036, 988, 902, 768, 636, 513, 405, 314, 246, 186, 132, 88.7, 54.0, 28.5,
      15.2, 7.90, 3.98, 1.95]
WD = [62.4, 97.3, 158, 243, 365, 530, 713, 853, 944, 992, 1011, 1008, 968, 890, 776, 642, 512,
      409, 323, 253, 202, 161, 125, 100, 80.0, 63.2, 49.4, 38.8, 29.5, 21.1, 14.1, 8.63, 4.55,
      2.43, 1.26, 0.64, 0.31]


def unit(v):
    return 1.0 if v >= 100 else (0.1 if v >= 10 else 0.01)


lines = []
for f in [0.5, 1, 2, 4, 6.3, 16, 80]:
    lines.append(f"|Wk({f})| = {abs(iso(f, *P['Wk'])):.6f}")
for f in [1, 2, 4, 10]:
    lines.append(f"|Wd({f})| = {abs(iso(f, *P['Wd'])):.6f}")
for f in [1, 4, 10]:
    lines.append(f"|Bz({f})| = {abs(bz(f)):.6f}")
for name, tab in (("Wk", WK), ("Wd", WD)):
    for f, v in zip(NOMINAL, tab):
        got = 1000 * abs(iso(f, *P[name]))
        d = abs(got - v) / unit(v)
        if d > 0.5:
            lines.append(f"{name} {f} Hz: {got:.3f} vs table {v} ({d:.2f} units of the last digit)")
f = np.linspace(4, 16, 1201)
r = abs(iso(f, *P["Wb_en"])) / abs(iso(f, *P["Wb_iso"]))
lines.append(f"EN/ISO Wb over 4-16 Hz: min {r.min():.4f}, max {r.max():.4f} at {f[np.argmax(r)]} Hz")
print("\n".join(lines))

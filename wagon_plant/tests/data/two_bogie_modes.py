"""Independent modal check of the two-bogie Manchester coach (wagon_plant::two_bogie).

Builds M, C, K element by element from the geometry in plain NumPy (no code shared with the Rust
crate), forms A = [[0, I], [-M^-1 K, -M^-1 C]] and prints every pole with Im > 0 as natural
frequency |lambda|/2pi (Hz) and damping ratio -Re/|lambda|, sorted by frequency, for the rigid car
body and for bending at 9 Hz. Run once with: .venv/bin/python wagon_plant/tests/data/two_bogie_modes.py
"""
import numpy as np

mc, ic, L, lc = 32000.0, 1.97e6, 25.0, 9.5
mb, ib, lb, mw = 2615.0, 1476.0, 1.28, 1813.0
kp, cp, ks, cs, kh = 2.4e6, 8.0e3, 0.86e6, 40.0e3, 2.5e9


def root():
    # First non-zero root of cosh(x) cos(x) = 1 by bisection.
    lo, hi = 4.5, 5.0

    def f(x):
        return np.cosh(x) * np.cos(x) - 1.0

    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if f(lo) * f(mid) <= 0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def shape(x):
    bl = root()
    s = (np.cosh(bl) - np.cos(bl)) / (np.sinh(bl) - np.sin(bl))
    b = bl / L * (x + L / 2)
    return np.cosh(b) + np.cos(b) - s * (np.sinh(b) + np.sin(b))


def modes(fb, zeta=0.02):
    bend = fb > 0
    names = ["zc", "tc"] + (["q"] if bend else []) + ["zb1", "tb1", "zb2", "tb2", "w1", "w2", "w3", "w4"]
    ix = {n: i for i, n in enumerate(names)}
    n = len(names)
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    for name, m in [("zc", mc), ("tc", ic), ("zb1", mb), ("tb1", ib), ("zb2", mb), ("tb2", ib),
                    ("w1", mw), ("w2", mw), ("w3", mw), ("w4", mw)]:
        M[ix[name], ix[name]] = m
    if bend:
        w = 2 * np.pi * fb
        M[ix["q"], ix["q"]] = mc
        K[ix["q"], ix["q"]] = mc * w * w
        C[ix["q"], ix["q"]] = 2 * zeta * mc * w

    def element(g, k, c):
        K[:] += k * np.outer(g, g)
        C[:] += c * np.outer(g, g)

    for zb, x in [("zb1", lc), ("zb2", -lc)]:
        g = np.zeros(n)
        g[ix["zc"]] = 1
        g[ix["tc"]] = x
        g[ix[zb]] = -1
        if bend:
            g[ix["q"]] = shape(x)
        element(g, ks, cs)
    for w, zb, tb, s in [("w1", "zb1", "tb1", lb), ("w2", "zb1", "tb1", -lb),
                         ("w3", "zb2", "tb2", lb), ("w4", "zb2", "tb2", -lb)]:
        g = np.zeros(n)
        g[ix[zb]] = 1
        g[ix[tb]] = s
        g[ix[w]] = -1
        element(g, kp, cp)
        K[ix[w], ix[w]] += kh
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    lam = np.linalg.eigvals(A)
    lam = sorted([p for p in lam if p.imag > 0], key=abs)
    return [(abs(p) / (2 * np.pi), -p.real / abs(p)) for p in lam]


for fb in [0.0, 9.0]:
    print(f"bending_frequency_hz = {fb}")
    for f, z in modes(fb):
        print(f"    ({f!r}, {z!r}),")

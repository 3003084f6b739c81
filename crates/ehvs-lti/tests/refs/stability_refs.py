"""Independent verdicts for the stability tests of issue 18 (tests/hinf.rs,
`stability_is_certified_without_roots`): exact rational Routh and Schur-Cohn
on the binary64 coefficients (Python fractions, no rounding at all), and the
largest root modulus by mpmath at 80 digits. Run: python3 stability_refs.py

Output (2026-12-21):
  (z-0.9)^20 doubles: Schur stable? False; max |root| = 1.20838
  (s+1)^200 doubles: Routh stable? False
  decimal (z-9/10)^20 (exact): Schur stable? True
  s^2 + 1e-12 s + 1: Routh stable? True
"""
from fractions import Fraction as F
import math
import mpmath as mp


def power_of_linear(r, n):
    # As the Rust test expands it: (x - r)^n in binary64, highest power first.
    c = [1.0]
    for _ in range(n):
        nxt = c + [0.0]
        for i in range(1, len(nxt)):
            nxt[i] -= r * c[i - 1]
        c = nxt
    return c


def schur_exact(a):
    a = [F(x) for x in a]
    while len(a) > 1:
        n = len(a) - 1
        k = a[n] / a[0]
        if abs(k) >= 1:
            return False
        a = [a[j] - k * a[n - j] for j in range(n)]
    return True


def routh_exact(a):
    a = [F(x) for x in a]
    if a[0] < 0:
        a = [-x for x in a]
    if any(x <= 0 for x in a):
        return False
    r0, r1 = a[0::2], a[1::2]
    for _ in range(2, len(a)):
        m = r0[0] / r1[0]
        nxt = [r0[i + 1] - m * (r1[i + 1] if i + 1 < len(r1) else 0) for i in range(len(r0) - 1)]
        if not nxt or nxt[0] <= 0:
            return False
        r0, r1 = r1, nxt
    return True


def main():
    mp.mp.dps = 80
    z20 = power_of_linear(0.9, 20)
    roots = mp.polyroots([mp.mpf(x) for x in z20], maxsteps=500, extraprec=500)
    print("(z-0.9)^20 doubles: Schur stable?", schur_exact(z20),
          "; max |root| =", mp.nstr(max(abs(x) for x in roots), 6))
    s200 = power_of_linear(-1.0, 200)
    print("(s+1)^200 doubles: Routh stable?", routh_exact(s200))
    exact = [F(math.comb(20, k)) * F(-9, 10) ** k for k in range(21)]
    print("decimal (z-9/10)^20 (exact): Schur stable?", schur_exact(exact))
    print("s^2 + 1e-12 s + 1: Routh stable?", routh_exact([1.0, 1e-12, 1.0]))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Reference numbers for tests/validate_cli.rs::dynamics_metrics_match_a_hand_computed_case.

The model P(s) = ln2/(s + ln2) with delay_s = 1 s, sampled at T = 1 s under
ZOH from rest: the pole maps to e^{-ln2 T} = 1/2 and the DC gain is 1, so

    yh(0) = 0,  yh(k+1) = yh(k)/2 + r(k - 1)/2   (r(-1) = 0: one sample of delay)

exactly, in binary fractions. The record (N = 30):

    r(k) = 1 if (5k mod 7) >= 3 else 0
    y(k) = yh(k) + (((13k + 5) mod 9) - 4)/64

Metrics as defined in crates/ehvs/src/ident/validate.rs (MATLAB compare's
NRMSE fit, VAF, max |e|, resid's biased correlations with means removed,
lags 1..L and 0..L with L = min(25, N-1), 99 % band 2.576/sqrt(N)). Sums
exact (fractions.Fraction), roots in mpmath at 40 digits; python3 + mpmath.
Run: python3 validate_cli_refs.py
"""
from fractions import Fraction as F
from mpmath import mp, mpf as _mpf, sqrt

mp.dps = 40


def mpf(x):
    x = F(x)
    return _mpf(x.numerator) / x.denominator


N = 30
r = [F(1) if (5 * k) % 7 >= 3 else F(0) for k in range(N)]
yh = [F(0)]
for k in range(N - 1):
    yh.append(yh[k] / 2 + (r[k - 1] if k >= 1 else 0) / 2)
y = [yh[k] + F(((13 * k + 5) % 9) - 4, 64) for k in range(N)]
e = [a - b for a, b in zip(y, yh)]
my = sum(y) / N
ss_y = sum((v - my) ** 2 for v in y)
fit = 100 * (1 - sqrt(mpf(sum(v * v for v in e))) / sqrt(mpf(ss_y)))
me = sum(e) / N
ec = [v - me for v in e]
ss_e = sum(v * v for v in ec)
vaf = 100 * (1 - mpf(ss_e) / mpf(ss_y))
mu = sum(r) / N
uc = [v - mu for v in r]
ss_u = sum(v * v for v in uc)
band = mpf("2.576") / sqrt(N)
L = min(25, N - 1)


def corr(a, b, t):
    return sum(a[k] * b[k - t] for k in range(t, N))


auto = [mpf(corr(ec, ec, t)) / mpf(ss_e) for t in range(L + 1)]
cross = [mpf(corr(ec, uc, t)) / sqrt(mpf(ss_e) * mpf(ss_u)) for t in range(L + 1)]
auto_out = sum(1 for t in range(1, L + 1) if abs(auto[t]) > band)
cross_out = sum(1 for t in range(0, L + 1) if abs(cross[t]) > band)
margin = min(abs(abs(c) - band) for c in auto[1:] + cross)
print("r =", [int(v) for v in r])
print("y =", [float(v) for v in y])
print(f"fit_percent = {mp.nstr(fit, 17)}")
print(f"vaf_percent = {mp.nstr(vaf, 17)}")
print(f"max_abs_err = {float(max(abs(v) for v in e))!r}")
print(f"residual_autocorr_outside = {auto_out}")
print(f"cross_corr_outside = {cross_out}")
print(f"band = {mp.nstr(band, 17)}, closest |rho| to the band: {mp.nstr(margin, 5)}")

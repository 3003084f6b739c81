#!/usr/bin/env python3
"""Independent references for crates/ehvs/tests/design_sampled.rs: constraints
(24)-(25) of the paper on the sampled loop that runs.

Run from the repository root:

    python3 crates/ehvs/tests/refs/make_sampled_refs.py > crates/ehvs/tests/refs/sampled_refs.rs

Needs only mpmath (tested with 1.3.0); deterministic. Nothing here uses the
Rust code or its formulas for the combined transfer functions: the loop is
built from first principles, in 50-digit arithmetic.

* Plant: P(s) = N/D in controllable canonical form (A, B, C, D); its
  zero-order hold at T is Phi = e^{AT}, Gamma = int_0^T e^{At} dt B, both read
  off mpmath's expm of the augmented matrix [[A, B], [0, 0]]*T, and
  P_d(z) = C (zI - Phi)^{-1} Gamma + D is evaluated by a linear solve at each
  z (no polynomial coefficients of P_d are formed).
* PID: the difference equations of crates/ehvs-core/src/pid.rs (module
  docs), written as a state-space system with state
  (I(k-1), D(k-1), e(k-1)):
      D(k) = a D(k-1) + b_d (e(k) - e(k-1)),  a = tau_f/(tau_f + T),
             b_d = k_d/(tau_f + T)
      I(k) = I(k-1) + b_i (e(k) + e(k-1))     (Tustin, b_i = k_i T/2)
             I(k-1) + b_i e(k)                (backward Euler, b_i = k_i T)
             I(k-1) + b_i e(k-1)              (forward Euler, b_i = k_i T)
      u(k) = k_p e(k) + D(k) + I(k)
  and K(z) = C_c (zI - A_c)^{-1} B_c + D_c.
* Loop: L(z) = g_v K(z) P_d(z) z^{-K} (g_v = k_v over the inverse model's
  slope, K samples of delay), S_d = 1/(1 + L), T_d = L/(1 + L); the weights
  W_S, W_T of eqs. (19)-(20) in factored form at s = j*omega.
* Suprema over 0 < omega <= pi/T of |W_S(j w) S_d(e^{j w T})| and of the
  T_d term: a grid of about 3000 points (1999 logarithmic from 1e-4 pi/T,
  1000 linear, ending at pi/T) at 20 digits, then every local maximum of the grid (and the
  Nyquist end) refined by golden section at 50 digits to a bracket of
  1e-22 rad/s; the largest refined value is the supremum.
* Closed-loop poles: eigenvalues (mpmath eig, 50 digits) of the closed-loop
  state matrix of plant, PID and delay line with e = -y; the largest modulus
  |z|max and ln|z|max / T.

Inputs are the decimal strings below; the Rust test uses the same decimal
literals (rounded once to binary64, a relative change of 1e-16, far below the
1e-9 tolerance of the test).
"""

import mpmath as mp

mp.mp.dps = 50


def mpf(x):
    return mp.mpf(x)


def canonical(num, den):
    """Controllable canonical form (MATLAB tf2ss layout) of num/den."""
    d0 = den[0]
    den = [x / d0 for x in den]
    num = [x / d0 for x in num]
    n = len(den) - 1
    num = [mpf(0)] * (n + 1 - len(num)) + num
    a = mp.zeros(n, n)
    for j in range(n):
        a[0, j] = -den[j + 1]
    for i in range(1, n):
        a[i, i - 1] = 1
    b = mp.zeros(n, 1)
    b[0] = 1
    c = mp.zeros(1, n)
    for j in range(n):
        c[0, j] = num[j + 1] - num[0] * den[j + 1]
    return a, b, c, num[0]


def zoh(num, den, t):
    a, b, c, d = canonical(num, den)
    n = a.rows
    m = mp.zeros(n + 1, n + 1)
    for i in range(n):
        for j in range(n):
            m[i, j] = a[i, j] * t
        m[i, n] = b[i] * t
    e = mp.expm(m)
    return e[0:n, 0:n], e[0:n, n], c, d


def ss_eval(a, b, c, d, z):
    n = a.rows
    x = mp.lu_solve(mp.eye(n) * z - a, b)
    return (c * x)[0, 0] + d


def pid_ss(kp, ki, kd, t, tau_f, rule):
    """(A_c, B_c, C_c, D_c) of the PID difference equations, state
    (I(k-1), D(k-1), e(k-1))."""
    a = tau_f / (tau_f + t)
    bd = kd / (tau_f + t)
    if rule == "tustin":
        bi = ki * t / 2
        ci_e, ci_prev = bi, bi
    elif rule == "backward-euler":
        bi = ki * t
        ci_e, ci_prev = bi, mpf(0)
    elif rule == "forward-euler":
        bi = ki * t
        ci_e, ci_prev = mpf(0), bi
    else:
        raise ValueError(rule)
    # I(k) = I(k-1) + ci_e e(k) + ci_prev e(k-1)
    # D(k) = a D(k-1) - bd e(k-1) + bd e(k)
    ac = mp.matrix([[1, 0, ci_prev], [0, a, -bd], [0, 0, 0]])
    bc = mp.matrix([[ci_e], [bd], [1]])
    # u(k) = kp e + D(k) + I(k)
    cc = mp.matrix([[1, a, ci_prev - bd]])
    dc = kp + ci_e + bd
    return ac, bc, cc, dc


class Loop:
    def __init__(self, case):
        self.case = case
        t = mpf(case["ts"])
        self.t = t
        num = [mpf(x) for x in case["num"]]
        den = [mpf(x) for x in case["den"]]
        self.phi, self.gam, self.c, self.d = zoh(num, den, t)
        kp, ki, kd = (mpf(x) for x in case["gains"])
        tau_f = t / 10 if case["tau_f"] is None else mpf(case["tau_f"])
        self.k = pid_ss(kp, ki, kd, t, tau_f, case["integrator"])
        self.gv = mpf(case["loop_gain"])
        self.delay = case["delay"]
        wc = 2 * mp.pi * mpf(case["cutoff_hz"])
        m1, n1, m2, n2 = (mpf(x) for x in case["bounds"])
        self.ws = lambda s: m1 * (s + wc) / (s + n1 * wc)
        self.wt = lambda s: m2 * (s / wc + 1) ** 2 / (n2 * s / wc + 1) ** 2

    def loop_gain(self, z):
        p = ss_eval(self.phi, self.gam, self.c, self.d, z)
        k = ss_eval(*self.k, z)
        return self.gv * k * p * z ** (-self.delay)

    def both(self, w):
        z = mp.expj(w * self.t)
        lz = self.loop_gain(z)
        s = 1 / (1 + lz)
        tt = lz / (1 + lz)
        jw = mp.mpc(0, w)
        return abs(self.ws(jw) * s), abs(self.wt(jw) * tt)

    def closed_loop_poles(self):
        """Eigenvalues of the closed loop: plant x, PID xc, delay line q."""
        phi, gam, c, d = self.phi, self.gam, self.c, self.d
        if d != 0:
            raise ValueError("biproper plant: not a strictly proper ZOH loop")
        ac, bc, cc, dc = self.k
        n, nk, K = phi.rows, 3, self.delay
        size = n + nk + K
        m = mp.zeros(size, size)
        # e(k) = -y(k) = -C x(k); u(k) = cc xc + dc e; applied u_a(k) = q_K
        # (the oldest entry of the delay line) or u(k) when K = 0.
        def u_row():
            row = [mpf(0)] * size
            for j in range(n):
                row[j] = -dc * self.gv * c[0, j]
            for j in range(nk):
                row[n + j] = self.gv * cc[0, j]
            return row
        u = u_row()
        # plant
        for i in range(n):
            for j in range(n):
                m[i, j] += phi[i, j]
            if K == 0:
                for j in range(size):
                    m[i, j] += gam[i] * u[j]
            else:
                m[i, n + nk + K - 1] += gam[i]
        # controller xc(k+1) = ac xc + bc e
        for i in range(nk):
            for j in range(nk):
                m[n + i, n + j] += ac[i, j]
            for j in range(n):
                m[n + i, j] += -bc[i] * c[0, j]
        # delay line: q1(k+1) = u(k), q_{i+1}(k+1) = q_i(k)
        if K > 0:
            for j in range(size):
                m[n + nk, j] += u[j]
            for i in range(1, K):
                m[n + nk + i, n + nk + i - 1] += 1
        ev = mp.eig(m, left=False, right=False)
        return max(abs(x) for x in ev)


def golden_max(f, lo, hi, tol):
    invphi = (mp.sqrt(5) - 1) / 2
    a, b = lo, hi
    c = b - invphi * (b - a)
    d = a + invphi * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - invphi * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + invphi * (b - a)
            fd = f(d)
    x = (a + b) / 2
    return f(x), x


def supremum(lp, which):
    wn = mp.pi / lp.t
    grid = sorted(
        set(
            [wn * mp.power(10, -4 + 4 * mpf(i) / 1999) for i in range(1999)]
            + [wn * mpf(i) / 1000 for i in range(1, 1001)]
        )
    )
    grid[-1] = wn
    with mp.workdps(20):
        vals = [lp.both(w)[which] for w in grid]
    cands = []
    for i in range(len(grid)):
        left = vals[i - 1] if i > 0 else mpf(-1)
        right = vals[i + 1] if i + 1 < len(grid) else mpf(-1)
        if vals[i] >= left and vals[i] >= right:
            cands.append(i)
    best = (mpf(-1), mpf(0))
    f = lambda w: lp.both(w)[which]
    for i in cands:
        lo = grid[i - 1] if i > 0 else grid[0] / 2
        hi = grid[i + 1] if i + 1 < len(grid) else wn
        v, w = golden_max(f, lo, hi, mpf("1e-22"))
        if v > best[0]:
            best = (v, w)
    # the Nyquist end itself (the supremum may be approached there)
    vn = f(wn)
    if vn >= best[0]:
        best = (vn, wn)
    return best


CASES = [
    # The measurement: paper gains, Tustin, tau_f = T/10, T = 0.1 s.
    dict(name="paper_t0p1", num=["21.620760", "14.488049"],
         den=["1", "22.163734", "13.738445"],
         gains=["0.01153700", "3.67703857", "0.00000918"], ts="0.1",
         tau_f=None, integrator="tustin", delay=0, loop_gain="1",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
    dict(name="paper_t0p05", num=["21.620760", "14.488049"],
         den=["1", "22.163734", "13.738445"],
         gains=["0.01153700", "3.67703857", "0.00000918"], ts="0.05",
         tau_f=None, integrator="tustin", delay=0, loop_gain="1",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
    dict(name="paper_t0p1_delay1", num=["21.620760", "14.488049"],
         den=["1", "22.163734", "13.738445"],
         gains=["0.01153700", "3.67703857", "0.00000918"], ts="0.1",
         tau_f=None, integrator="tustin", delay=1, loop_gain="1",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
    dict(name="paper_t0p1_backward_euler", num=["21.620760", "14.488049"],
         den=["1", "22.163734", "13.738445"],
         gains=["0.01153700", "3.67703857", "0.00000918"], ts="0.1",
         tau_f=None, integrator="backward-euler", delay=0, loop_gain="1",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
    dict(name="paper_t0p1_forward_euler", num=["21.620760", "14.488049"],
         den=["1", "22.163734", "13.738445"],
         gains=["0.01153700", "3.67703857", "0.00000918"], ts="0.1",
         tau_f=None, integrator="forward-euler", delay=0, loop_gain="1",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
    # k_v at 1.8 times the inverse model's slope (issue 14, item 4).
    dict(name="paper_t0p1_gain1p8", num=["21.620760", "14.488049"],
         den=["1", "22.163734", "13.738445"],
         gains=["0.01153700", "3.67703857", "0.00000918"], ts="0.1",
         tau_f=None, integrator="tustin", delay=0, loop_gain="1.8",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
    # A third-order plant 40(s + 3)/((s + 2)(s^2 + 4s + 29)), a PID with a
    # real derivative, tau_f = 4 ms, two samples of delay, other weights.
    dict(name="third_order_delay2", num=["40", "120"],
         den=["1", "6", "37", "58"],
         gains=["0.08", "1.5", "0.004"], ts="0.02", tau_f="0.004",
         integrator="tustin", delay=2, loop_gain="1", cutoff_hz="0.5",
         bounds=["0.8", "0.05", "0.3", "0.05"]),
    # Issue 14, item 3: the demo's model set (plant.toml of `ehvs demo`,
    # master seed 1, candidates[7], the worst for the paper's gains at 0.1 s)
    # with the paper's gains; checked by tests/design_robust.rs.
    dict(name="demo_candidate7_paper_t0p1", num=["20.948121115118784", "22.368783191445026"],
         den=["1", "22.80219475838304", "22.53865288603386"],
         gains=["0.01153700", "3.67703857", "0.00000918"], ts="0.1",
         tau_f=None, integrator="tustin", delay=0, loop_gain="1",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
    # The min-max gains `ehvs design pid --ts 0.1` reports (seed 1) on the
    # paper's plant: this recomputes their sampled norms, not their optimality.
    dict(name="paper_minmax_t0p1", num=["21.620760", "14.488049"],
         den=["1", "22.163734", "13.738445"],
         gains=["0.012761899071860037", "3.972571775855982", "1.0049960388303492e-05"],
         ts="0.1", tau_f=None, integrator="tustin", delay=0, loop_gain="1",
         cutoff_hz="1", bounds=["0.6", "0.01", "0.5", "0.01"]),
]


def fmt(x):
    return mp.nstr(x, 25, min_fixed=-4, max_fixed=6, strip_zeros=False)


def lit(s):
    """A decimal string as a Rust f64 literal."""
    return s if ("." in s or "e" in s) else s + ".0"


def main():
    print("// @generated by crates/ehvs/tests/refs/make_sampled_refs.py (mpmath %s, 50 digits)."
          % mp.__version__)
    print("// Do not edit: rerun the script. Suprema over 0 < w <= pi/T; peaks in rad/s.")
    print("pub const CASES: &[SampledRef] = &[")
    for case in CASES:
        lp = Loop(case)
        zmax = lp.closed_loop_poles()
        ws, wsw = supremum(lp, 0)
        wt, wtw = supremum(lp, 1)
        tau = "None" if case["tau_f"] is None else "Some(%s)" % lit(case["tau_f"])
        print("    SampledRef {")
        print('        name: "%s",' % case["name"])
        print("        num: &[%s]," % ", ".join(lit(x) for x in case["num"]))
        print("        den: &[%s]," % ", ".join(lit(x) for x in case["den"]))
        print("        gains: [%s]," % ", ".join(lit(x) for x in case["gains"]))
        print("        ts_s: %s," % lit(case["ts"]))
        print("        tau_f_s: %s," % tau)
        print('        integrator: "%s",' % case["integrator"])
        print("        delay_samples: %d," % case["delay"])
        print("        loop_gain: %s," % lit(case["loop_gain"]))
        print("        cutoff_hz: %s," % lit(case["cutoff_hz"]))
        print("        bounds: [%s]," % ", ".join(lit(x) for x in case["bounds"]))
        print("        ws_s: %s," % fmt(ws))
        print("        ws_s_peak_rad_s: %s," % fmt(wsw))
        print("        wt_t: %s," % fmt(wt))
        print("        wt_t_peak_rad_s: %s," % fmt(wtw))
        print("        max_pole_abs: %s," % fmt(zmax))
        print("        max_pole_ln_over_ts: %s," % fmt(mp.log(zmax) / lp.t))
        print("    },")
    print("];")


if __name__ == "__main__":
    main()

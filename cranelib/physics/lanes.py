"""The Newmark-β kernels of :mod:`cranelib.physics.newmark`, several configurations per instruction.

:func:`integrate_lanes` integrates a batch in blocks of :data:`LANES` configurations that march in lockstep
(a structure-of-arrays block: every modal quantity is stored ``(N, LANES)``, every scalar ``(LANES,)``),
``prange`` over the blocks. The innermost loop of every pass runs over the lanes with the same
operations for each, which LLVM turns into SIMD instructions (``<4 x double>`` on AVX2; checked by
``tests/physics/test_lanes.py`` and reported by ``benchmarks/bench_simulation.py``).

Same numbers as the reference kernels, bit for bit: each lane performs exactly the operations of
:func:`cranelib.physics.newmark.integrate_batch` for its configuration, in the same order (the lanes are
side by side, nothing is summed across them, and there is no ``fastmath``: no reassociation and no
fused multiply-add). ``sin`` and ``cos`` are evaluated lane by lane with the same scalar library calls
(``exact=1``, the default). ``exact=0`` (``simulate_batch(kernel="lanes_fast")``) evaluates them with
:func:`sincos` instead, inline arithmetic that stays vectorized, within 1 ulp of the library (bit for bit
in about 97 % of arguments, in all below 1e-3 rad); it is *not* bit for bit, and both schemes carry a
1-ulp difference forward: on the sampled configurations (swings near 0.01 rad) the implicit scheme's
curves came out identical and the paper scheme's within 1e-12 (deflection, swing) to 2e-10 (acceleration)
relative, on large swings (0.4 to 1.5 rad) the implicit scheme's within 1e-12 to 9e-12, in each case
no further than the reference's own curves move under a one-ulp change of ``EI`` (tested).
Where the reference stops a configuration (a failed check, Newton not converged) the lane is frozen
(it writes nothing more) while the others go on; the implicit scheme's Newton loop runs until every
live lane has converged or ``maxit`` is reached, a converged lane's state being held (a masked update),
so each lane takes exactly the iterations the reference takes. The last block of a batch whose size is
not a multiple of :data:`LANES` is padded with copies of its last row, which write nothing.

Each kernel is compiled per scheme (:data:`KERNELS`; the scheme is a constant of the compiled block, whose
other branch numba prunes before compiling), so a batch compiles its own scheme's step only.

Where the time goes (measured on one thread, AMD EPYC with AVX-512 at 2.25 GHz, 10 modes, 1501 samples, per
configuration-step; ``benchmarks/bench_simulation.py`` records it): the reference 75 to 80 ns (paper) and
about 157 ns (implicit); the lanes 42 and 65 ns, of which the library's sin-cos pairs (scalar calls,
one per step in the paper scheme, one per Newton iteration in the implicit scheme) cost about 8 and 20 ns
(what ``exact=0`` saves), the four curves about 14 ns: one core's write bandwidth for 32 bytes per step
(about 4 GB/s with read-for-ownership; 1000 configurations write 48 MB, 11 ms into memory already touched,
17 ms into fresh memory, whose page faults the reference pays too) and the scalar per-lane part of
:func:`_lrecord`. Buffering a block's outputs to store them as vectors and copy whole row segments was
measured no faster. Of the remaining lane loops the
accumulations (``phA[i] += ...`` per mode) go through memory, one store-to-load forwarding per mode. A
3x speed-up over the reference (26 ns paper, 53 ns implicit) is therefore out of reach while the
outputs are four fresh curves and the numbers stay bit for bit.

The block's working arrays live on the stack (:func:`_stack`, one ``alloca`` each): LLVM then knows they
do not overlap each other or the tables, which is what lets it vectorize without run-time overlap
checks. Hence the bound :data:`MAX_MODES` on the number of modes (beyond it
:func:`cranelib.physics.simulate.simulate_batch` uses the reference kernel).

Outputs (``keep``, a bit mask, :data:`KEEP_BITS`): any of the four curves at ``x`` and the peak
deflection (``u_max`` and its step, the first maximum as ``numpy.argmax`` picks it), and with
:data:`RANGE_BIT` the peak ``|w|`` and ``|theta|`` (the model's validity check); a curve not kept
is never written (its array may be a ``(1, 1)`` placeholder). ``last[i]`` receives ``(w, w', w'', theta)``
at the step where configuration ``i`` failed (status 1, 3, 4), so a failure can be described without
the curves. Status codes and failure steps are those of the reference kernel.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

from .newmark import _constants, _initial_state, _workspace
from .schemes import GAMMA, KEEP_BITS, LANES, MAX_MODES, RANGE_BIT  # noqa: F401  (the sizes live without numba)


@intrinsic
def _stack_ptr(typingctx, n):
    """A pointer to ``n`` float64 on the stack of the calling function (an ``alloca``)."""
    sig = types.CPointer(types.float64)(types.intp)

    def codegen(context, builder, signature, args):
        return builder.alloca(ir.DoubleType(), size=args[0])

    return sig, codegen


@njit(cache=True, _nrt=False, inline="always")
def _stack(rows, cols):
    """A ``(rows, cols)`` float64 array on the caller's stack (uninitialized)."""
    return numba.carray(_stack_ptr(rows * cols), (rows, cols))


# ------------------------------------------------------------------------------------------------------
# sin and cos without a library call, so that the lane loops that need them stay vectorized. The
# reduction and the kernels are those of musl (fdlibm): x = k pi/2 + (y0 + y1), k rounded to nearest,
# pi/2 in three pieces (Cody-Waite, 118 bits; exact products for |k| < 2^20), then minimax polynomials
# on [-pi/4, pi/4] with the tail y1 folded in; the quadrant picks and signs by selects. Measured against
# math.sin/math.cos (tests/physics/test_lanes.py): at most 1 ulp off anywhere the reduction holds (|x| <= SINCOS_RANGE),
# bit for bit equal in about 97 % of the arguments. Beyond SINCOS_RANGE (and for inf, NaN) the library is called.
# ------------------------------------------------------------------------------------------------------

#: Largest ``|x|`` (rad) the inline sin/cos reduces itself; beyond it (never inside the model's range) math.sin/cos.
SINCOS_RANGE = 1.0e5
_INVPIO2 = 6.36619772367581382433e-01
_TOINT = 6755399441055744.0  # 1.5 * 2^52: (y + _TOINT) - _TOINT rounds y to the nearest integer (|y| < 2^51)
_PIO2_1 = 1.57079632673412561417e+00  # the first 33 bits of pi/2
_PIO2_2 = 6.07710050630396597660e-11  # the next 33 bits
_PIO2_2T = 2.02226624879595063154e-21  # pi/2 - _PIO2_1 - _PIO2_2
_S1, _S2, _S3 = -1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04
_S4, _S5, _S6 = 2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10
_C1, _C2, _C3 = 4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05
_C4, _C5, _C6 = -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11


@njit(cache=True, _nrt=False, inline="always", error_model="numpy")
def sincos(x):
    """``(sin x, cos x)`` in plain arithmetic (no call, no branch: vectorizable), within 1 ulp of libm.

    Valid for ``|x| <= SINCOS_RANGE`` (rad); the lanes call the library beyond it.
    """
    fn = (x * _INVPIO2 + _TOINT) - _TOINT  # the nearest multiple of pi/2
    r = x - fn * _PIO2_1  # exact
    w = fn * _PIO2_2  # exact
    t = r
    r = t - w
    w = fn * _PIO2_2T - ((t - r) - w)
    y0 = r - w  # x - fn pi/2 = y0 + y1, |y0| <= pi/4
    y1 = (r - y0) - w
    j = fn - 4.0 * ((fn * 0.25 + _TOINT) - _TOINT)  # the quadrant, in {-2, -1, 0, 1, 2}
    z = y0 * y0
    zz = z * z
    rs = _S2 + z * (_S3 + z * _S4) + z * zz * (_S5 + z * _S6)
    v = z * y0
    s = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * _S1)
    rc = z * (_C1 + z * (_C2 + z * _C3)) + zz * zz * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    wc = 1.0 - hz
    c = wc + (((1.0 - wc) - hz) + (z * rc - y0 * y1))
    odd = abs(j) == 1.0
    sn = c if odd else s
    cs = s if odd else c
    sn = -sn if (j == 2.0 or j == -2.0 or j == -1.0) else sn
    cs = -cs if (j == 1.0 or j == 2.0 or j == -2.0) else cs
    return sn, cs


@njit(cache=True, _nrt=False, inline="always", error_model="numpy")
def _lsincos(th, sn, cs, exact):
    """``sn[i], cs[i] = sin, cos(th[i])`` for every lane: the library's (``exact``) or :func:`sincos`."""
    W = th.shape[0]
    if exact:
        for i in range(W):
            sn[i] = math.sin(th[i])
            cs[i] = math.cos(th[i])
        return
    n_far = 0
    for i in range(W):
        s_, c_ = sincos(th[i])
        sn[i] = s_
        cs[i] = c_
        n_far += not (abs(th[i]) <= SINCOS_RANGE)
    if n_far != 0:
        for i in range(W):
            if not (abs(th[i]) <= SINCOS_RANGE):
                sn[i] = math.sin(th[i])
                cs[i] = math.cos(th[i])


# ------------------------------------------------------------------------------------------------------
# Inside a block of W lanes:
#   lp = (m_p, l, hb, mcp, mpl, wh, limit)          (W,) each: per-lane constants (see newmark's `con`)
#   ls = (th, dth, ddth, alive, t0, ..., t9)       (W,) each: swing state, 1.0/0.0 alive flag, scratch
#   lv = (k, dinv, q, dq, ddq, A, B, G)            (N, W) each: the modal quantities of newmark's `work`
#   sh = (g, e, dt, H)                             shared: gravity, coupling, time step, scratch (N,)
# ------------------------------------------------------------------------------------------------------


@njit(cache=True, _nrt=False, inline="always", error_model="numpy")
def _lstep_paper(n, lp, ls, lv, sh, tables):
    """The lanes' version of :func:`cranelib.physics.newmark._step_paper` (same operations per lane)."""
    W = ls[0].shape[0]
    m_p, l, hb, mcp, mpl, wh = lp[0], lp[1], lp[2], lp[3], lp[4], lp[5]
    th, dth, ddth = ls[0], ls[1], ls[2]
    sn, cs, sinc, A_th, B_th, phA, dphB, coef, f_th = ls[4], ls[5], ls[6], ls[7], ls[8], ls[9], ls[10], ls[11], ls[12]
    hg, hp = ls[13], ls[14]
    dinv, q, dq, ddq, A, G = lv[1], lv[2], lv[3], lv[4], lv[5], lv[7]
    g, e = sh[0], sh[1]
    a, PH, DPH, DDPH, XD, XDD = tables[0], tables[2], tables[3], tables[4], tables[5], tables[6]
    a0, a1, a2, a3, a4, a5, a6, a7 = a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]
    N = q.shape[0]
    m = n - 1
    xd = XD[m]
    xdd = XDD[m]
    _lsincos(th, sn, cs, sh[4])
    for i in range(W):
        sinc[i] = 1.0 - th[i] * th[i] / 6.0 if abs(th[i]) < 1e-4 else sn[i] / th[i]
    for i in range(W):
        A_th[i] = a0 * th[i] + a2 * dth[i] + a3 * ddth[i]
        B_th[i] = a1 * th[i] + a4 * dth[i] + a5 * ddth[i]
        phA[i] = 0.0
        dphB[i] = 0.0
    for j in range(N):
        phm = PH[m, j]
        dphm = DPH[m, j]
        for i in range(W):
            Aj = a0 * q[j, i] + a2 * dq[j, i] + a3 * ddq[j, i]
            A[j, i] = Aj
            phA[i] += phm * Aj
            dphB[i] += dphm * (a1 * q[j, i] + a4 * dq[j, i] + a5 * ddq[j, i])
    xddn = XDD[n]
    for i in range(W):
        coef[i] = e * (-mpl[i] * sn[i] * A_th[i] + mcp[i] * phA[i] - mpl[i] * cs[i] * dth[i] * B_th[i]
                       + 2.0 * mcp[i] * xd * dphB[i])
        f_th[i] = (-mpl[i] * xddn * cs[i] + mpl[i] * l[i] * A_th[i]
                   - e * mpl[i] * sn[i] * (phA[i] + 2.0 * xd * dphB[i]))
        hg[i] = 0.0
        hp[i] = 0.0
    c1 = 2.0 * a1 * xd + xdd
    c2 = xd * xd
    for j in range(N):
        phm = PH[m, j]
        phn = PH[n, j]
        hj = a0 * phm + c1 * DPH[m, j] + c2 * DDPH[m, j]
        for i in range(W):
            gj = dinv[j, i] * (mcp[i] * g * phn + hb[i] * A[j, i] + coef[i] * phm)
            G[j, i] = gj
            hg[i] += hj * gj
            hp[i] += hj * dinv[j, i] * phm
    sigma = coef  # coef is spent: reuse its lane vector
    for i in range(W):
        s_ = m_p[i] * g * l[i] * sinc[i] + a0 * mpl[i] * l[i]
        c_ = -e * mpl[i] * (a0 * sn[i] + a1 * cs[i] * dth[i])
        r_h = -e * mpl[i] * sn[i]
        a11 = 1.0 + wh[i] * hp[i]
        det = a11 * s_ - hp[i] * c_ * r_h
        eta = (hg[i] * s_ - hp[i] * c_ * f_th[i]) / det
        th_new = (a11 * f_th[i] - r_h * hg[i]) / det
        sigma[i] = wh[i] * eta + c_ * th_new
        ddth_new = a0 * th_new - A_th[i]
        dth[i] = dth[i] + a6 * ddth[i] + a7 * ddth_new
        th[i] = th_new
        ddth[i] = ddth_new
    for j in range(N):
        phm = PH[m, j]
        for i in range(W):
            qj = G[j, i] - dinv[j, i] * phm * sigma[i]
            ddqj = a0 * qj - A[j, i]
            dq[j, i] = dq[j, i] + a6 * ddq[j, i] + a7 * ddqj
            ddq[j, i] = ddqj
            q[j, i] = qj


@njit(cache=True, _nrt=False, inline="always", error_model="numpy")
def _lnewton_update(n, act, lp, ls, lv, sh, tables, kin):
    """One masked Newton correction of the lanes (:func:`cranelib.physics.newmark._newton_update` per lane).

    Lanes with ``act[i] == 0`` keep ``theta`` and ``q``. Leaves the correction of theta in ``ls[13]``,
    the largest modal correction and coordinate in ``ls[14]``, ``ls[15]``.
    """
    W = ls[0].shape[0]
    l, hb, mcp, mpl, wh = lp[1], lp[2], lp[3], lp[4], lp[5]
    th = ls[0]
    A_th, B_th, hp, a11 = ls[7], ls[8], ls[9], ls[10]
    s1, s2, s3, t1 = ls[4], ls[5], ls[6], ls[11]
    d_th, dmax, qmax, tot = ls[13], ls[14], ls[15], ls[12]
    snv, csv = ls[16], ls[17]
    k, dinv, q, dq, ddq, A, B = lv[0], lv[1], lv[2], lv[3], lv[4], lv[5], lv[6]
    g, e, H = sh[0], sh[1], sh[3]
    a, PH, DPH, DDPH = tables[0], tables[2], tables[3], tables[4]
    xd, xdd, c2 = kin
    a0, a1, a7 = a[0], a[1], a[7]
    N = q.shape[0]
    for i in range(W):
        s1[i] = 0.0
        s2[i] = 0.0
        s3[i] = 0.0
        t1[i] = 0.0
    for j in range(N):
        phn = PH[n, j]
        dphn = DPH[n, j]
        ddphn = DDPH[n, j]
        hj = H[j]
        for i in range(W):
            ddqj = a0 * q[j, i] - A[j, i]
            dqj = B[j, i] + a7 * ddqj
            ddq[j, i] = ddqj
            dq[j, i] = dqj
            s1[i] += phn * ddqj
            s2[i] += dphn * (2.0 * xd * dqj + xdd * q[j, i])
            s3[i] += ddphn * q[j, i]
            t1[i] += hj * dinv[j, i] * (hb[i] * ddqj + k[j, i] * q[j, i])
    _lsincos(th, snv, csv, sh[4])
    for i in range(W):
        ddth = a0 * th[i] - A_th[i]
        dth = B_th[i] + a7 * ddth
        wdd = s1[i] + s2[i] + c2 * s3[i]
        sn = snv[i]
        cs = csv[i]
        load = e * (mcp[i] * wdd - mpl[i] * (ddth * sn + dth * dth * cs)) - mcp[i] * g
        R_th = mpl[i] * (l[i] * ddth - e * wdd * sn + g * sn + xdd * cs)
        s_ = mpl[i] * (l[i] * a0 - e * wdd * cs + g * cs - xdd * sn)
        c_ = -e * mpl[i] * (a0 * sn + ddth * cs + 2.0 * a1 * dth * cs - dth * dth * sn)
        r_h = -e * mpl[i] * sn
        hg = -t1[i] - hp[i] * load
        det = a11[i] * s_ - hp[i] * c_ * r_h
        eta = (hg * s_ + hp[i] * c_ * R_th) / det
        dt_i = (-a11[i] * R_th - r_h * hg) / det
        tot[i] = load + wh[i] * eta + c_ * dt_i
        d_th[i] = dt_i
        if act[i] != 0.0:
            th[i] += dt_i
        qmax[i] = 0.0
        dmax[i] = 0.0
    for j in range(N):
        phn = PH[n, j]
        for i in range(W):
            dj = -dinv[j, i] * (hb[i] * ddq[j, i] + k[j, i] * q[j, i] + phn * tot[i])
            qj = q[j, i] + dj
            q[j, i] = qj if act[i] != 0.0 else q[j, i]
            qmax[i] = max(qmax[i], abs(qj))
            dmax[i] = max(dmax[i], abs(dj))


@njit(cache=True, _nrt=False, inline="always", error_model="numpy")
def _lstep_implicit(n, lp, ls, lv, sh, tables, newton, act):
    """The lanes' version of :func:`cranelib.physics.newmark._step_implicit`.

    ``act`` (W,) enters as the live lanes (1.0) and leaves as the lanes that did not converge.
    """
    W = ls[0].shape[0]
    wh = lp[5]
    th, dth, ddth = ls[0], ls[1], ls[2]
    A_th, B_th, hp, a11 = ls[7], ls[8], ls[9], ls[10]
    d_th, dmax, qmax = ls[13], ls[14], ls[15]
    dinv, q, dq, ddq, A, B = lv[1], lv[2], lv[3], lv[4], lv[5], lv[6]
    dt, H = sh[2], sh[3]
    a, PH, DPH, DDPH, XD, XDD = tables[0], tables[2], tables[3], tables[4], tables[5], tables[6]
    rtol, atol, maxit = newton
    a0, a1, a2, a3, a6, a7 = a[0], a[1], a[2], a[3], a[6], a[7]
    N = q.shape[0]
    xd = XD[n]
    xdd = XDD[n]
    c1 = 2.0 * a1 * xd + xdd
    c2 = xd * xd
    for i in range(W):
        A_th[i] = a0 * th[i] + a2 * dth[i] + a3 * ddth[i]
        B_th[i] = dth[i] + a6 * ddth[i]
        th[i] = th[i] + dt * dth[i] + 0.5 * dt * dt * ddth[i]  # predictor
        hp[i] = 0.0
    for j in range(N):
        phn = PH[n, j]
        hj = a0 * phn + c1 * DPH[n, j] + c2 * DDPH[n, j]
        H[j] = hj
        for i in range(W):
            A[j, i] = a0 * q[j, i] + a2 * dq[j, i] + a3 * ddq[j, i]
            B[j, i] = dq[j, i] + a6 * ddq[j, i]
            q[j, i] = q[j, i] + dt * dq[j, i] + 0.5 * dt * dt * ddq[j, i]
            hp[i] += hj * dinv[j, i] * phn
    for i in range(W):
        a11[i] = 1.0 + wh[i] * hp[i]
    kin = (xd, xdd, c2)
    for it in range(maxit):
        n_act = 0
        for i in range(W):
            n_act += act[i] != 0.0
        if n_act == 0:
            break
        _lnewton_update(n, act, lp, ls, lv, sh, tables, kin)
        for i in range(W):
            if act[i] != 0.0 and abs(d_th[i]) <= rtol * abs(th[i]) + atol and dmax[i] <= rtol * qmax[i] + atol:
                act[i] = 0.0
    for i in range(W):
        ddth[i] = a0 * th[i] - A_th[i]
        dth[i] = B_th[i] + a7 * ddth[i]
    for j in range(N):
        for i in range(W):
            ddq[j, i] = a0 * q[j, i] - A[j, i]
            dq[j, i] = B[j, i] + a7 * ddq[j, i]


@njit(cache=True, _nrt=False, inline="always", error_model="numpy")
def _lrecord(n, i0, ns, lp, ls, lv, tables, keep, outs, peak, last, status, fail_step):
    """Outputs and checks of step ``n`` for the live lanes (:func:`cranelib.physics.newmark._record`).

    Returns the number of lanes still alive.
    """
    W = ls[0].shape[0]
    limit = lp[6]
    th, dth, ddth, alive = ls[0], ls[1], ls[2], ls[3]
    wv, dwv, ddwv = ls[4], ls[5], ls[6]
    q, dq, ddq = lv[2], lv[3], lv[4]
    ph_out = tables[7]
    out_w, out_dw, out_ddw, out_th = outs
    u_max, k_max, w_abs, th_abs = peak
    N = q.shape[0]
    for i in range(W):
        wv[i] = 0.0
        dwv[i] = 0.0
        ddwv[i] = 0.0
    for j in range(N):
        pj = ph_out[j]
        for i in range(W):
            wv[i] += pj * q[j, i]
            dwv[i] += pj * dq[j, i]
            ddwv[i] += pj * ddq[j, i]
    n_alive = 0
    for i in range(W):
        if alive[i] == 0.0:
            continue
        r = i0 + i
        w_, dw_, ddw_, t_ = wv[i], dwv[i], ddwv[i], th[i]
        if (keep & 1) != 0:
            out_w[r, n] = w_
        if (keep & 2) != 0:
            out_dw[r, n] = dw_
        if (keep & 4) != 0:
            out_ddw[r, n] = ddw_
        if (keep & 8) != 0:
            out_th[r, n] = t_
        if (keep & 16) != 0 and (n == 0 or w_ > u_max[r]):
            u_max[r] = w_
            k_max[r] = n
        if (keep & 32) != 0:
            if n == 0 or abs(w_) > w_abs[r]:
                w_abs[r] = abs(w_)
            if n == 0 or abs(t_) > th_abs[r]:
                th_abs[r] = abs(t_)
        st = 0
        if not (math.isfinite(w_) and math.isfinite(dw_) and math.isfinite(ddw_) and math.isfinite(t_)
                and math.isfinite(dth[i]) and math.isfinite(ddth[i])):
            st = 1
        elif abs(t_) >= 0.5 * math.pi:
            st = 3
        elif abs(w_) > limit[i]:
            st = 4
        if st != 0:
            status[r] = st
            fail_step[r] = n
            last[r, 0] = w_
            last[r, 1] = dw_
            last[r, 2] = ddw_
            last[r, 3] = t_
            alive[i] = 0.0
        else:
            n_alive += 1
    return n_alive


def _block_kernel(scheme):
    """The jitted block of :data:`LANES` rows with ``scheme`` (:data:`SCHEMES`), a constant of the code."""
    @njit(cache=True, error_model="numpy")
    def block(i0, W, X, shared, tables, newton, keep, outs, peak, last, status, fail_step, exact):
        """Integrate rows ``i0 .. i0 + W - 1`` of ``X`` (those below ``len(X)``) in lockstep."""
        ns = X.shape[0]
        a, k_unit = tables[0], tables[1]
        nt, N = tables[2].shape
        L, g, th0, dth0, e = shared
        lpa = _stack(7, W)
        lsa = _stack(18, W)
        Ha = _stack(1, N)
        lp = (lpa[0], lpa[1], lpa[2], lpa[3], lpa[4], lpa[5], lpa[6])
        ls = (lsa[0], lsa[1], lsa[2], lsa[3], lsa[4], lsa[5], lsa[6], lsa[7], lsa[8], lsa[9], lsa[10], lsa[11],
              lsa[12], lsa[13], lsa[14], lsa[15], lsa[16], lsa[17])
        # one alloca per modal vector: LLVM can then tell them apart (offsets of N rows inside one would not)
        lv = (_stack(N, W), _stack(N, W), _stack(N, W), _stack(N, W), _stack(N, W), _stack(N, W), _stack(N, W),
              _stack(N, W))
        act = _stack(1, W)[0]
        # per-lane set-up with the reference's own functions (a padding lane copies the last row, and is dead)
        for i in range(W):
            r = min(i0 + i, ns - 1)
            cfg = (X[r, 0], X[r, 1], X[r, 2], X[r, 3], X[r, 4], L, g, th0, dth0, e)
            con = _constants(cfg, a)
            work = _workspace(cfg, a, k_unit, con[0])
            th, dth, ddth = _initial_state(cfg, tables, con, work)
            lpa[0, i] = cfg[3]
            lpa[1, i] = cfg[4]
            lpa[2, i] = con[0]
            lpa[3, i] = con[1]
            lpa[4, i] = con[2]
            lpa[5, i] = con[3]
            lpa[6, i] = con[5]
            lsa[0, i] = th
            lsa[1, i] = dth
            lsa[2, i] = ddth
            lsa[3, i] = 1.0 if i0 + i < ns else 0.0
            for j in range(N):
                for v in range(5):
                    lv[v][j, i] = work[v][j]
        sh = (g, e, a[7] / GAMMA, Ha[0], exact)
        alive = ls[3]
        for n in range(nt):
            if n > 0:
                if scheme == 1:
                    _lstep_paper(n, lp, ls, lv, sh, tables)
                else:
                    for i in range(W):
                        act[i] = alive[i]
                    _lstep_implicit(n, lp, ls, lv, sh, tables, newton, act)
                    for i in range(W):
                        if act[i] != 0.0:  # alive, not converged
                            status[i0 + i] = 2
                            fail_step[i0 + i] = n
                            alive[i] = 0.0
            if _lrecord(n, i0, ns, lp, ls, lv, tables, keep, outs, peak, last, status, fail_step) == 0:
                break
        for i in range(W):
            if alive[i] != 0.0:
                status[i0 + i] = 0
                fail_step[i0 + i] = nt - 1

    return block


_block_implicit, _block_paper = _block_kernel(0), _block_kernel(1)


def _lanes_kernel(scheme):
    @njit(cache=True, parallel=True)
    def integrate(X, shared, tables, newton, keep, outs, peak, last, status, fail_step, lanes, exact):
        ns = X.shape[0]
        nb = (ns + lanes - 1) // lanes
        for b in prange(nb):
            if scheme == 1:
                _block_paper(b * lanes, lanes, X, shared, tables, newton, keep, outs, peak, last, status, fail_step,
                             exact)
            else:
                _block_implicit(b * lanes, lanes, X, shared, tables, newton, keep, outs, peak, last, status,
                                fail_step, exact)

    return integrate


#: The compiled kernels per scheme code (:data:`cranelib.physics.schemes.SCHEMES`), the arguments of
#: :func:`integrate_lanes` but the scheme.
KERNELS = (_lanes_kernel(0), _lanes_kernel(1))


def integrate_lanes(X, shared, scheme, tables, newton, keep, outs, *rest):
    """Integrate every row of ``X = [EI, m_b, m_c, m_p, l]`` (shape ``(ns, 5)``), :data:`LANES` at a time.

    ``rest = (peak, last, status, fail_step, lanes, exact)``. The arguments are those of
    :func:`cranelib.physics.newmark.integrate_batch` plus ``keep`` (bit mask of :data:`KEEP_BITS`, and
    :data:`RANGE_BIT`), ``peak = (u_max (ns,), k_max (ns,) int64, |w| max (ns,), |theta| max (ns,))``, ``last``
    (ns, 4), the block size ``lanes`` and ``exact`` (1: the library's sin/cos, 0: :func:`sincos`). A curve of
    ``outs`` is written only when its bit is set. Each block writes only its own rows. ``scheme`` picks the
    compiled kernel (:data:`KERNELS`).
    """
    return KERNELS[scheme](X, shared, tables, newton, keep, outs, *rest)

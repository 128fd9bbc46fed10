"""The heavy cable under several trolleys: the elastic catenary in N + 1 segments.

The one-load solve of ``catenary.py`` generalised (docs/model.md, "Several riders on one
line"): between support A, the loads in order along the line and support B hang N + 1
elastic catenary segments (Irvine, *Cable Structures*, 1981, ch. 2), each with its own
horizontal force ``H_k`` and vertical force ``V0_k`` at its start (z up) and its own
unstretched length ``s_k``, ``sum s_k = L``.  The trolleys' wheels are frictionless, so the
tension is continuous at each load; the unknowns ``(H_k, V0_k)`` for k = 0..N and
``s_0..s_{N-1}`` (``s_N = L - sum``) solve the ``3N + 2`` equations: each segment's end at
the next point, and ``T1(k - 1) = T0(k)`` at each load.  As for one load the solution
minimises the cable's energy over the shape and the split, so the force on each load is
minus the gradient of that energy (:func:`cable_energy`): ``E + W`` stays an invariant.

Newton's method on the whole system (a dense linear solve of order ``3N + 2``, at most 62),
warm-started from the last solution held in the caller's array ``ws[o:]`` (layout: the
``3N + 2`` unknowns, then a flag), cold from the straight elastic segments as ``catenary``
does.  With N = 0 it is the unloaded cable.
"""

import math

from slide_sim.core import catenary as cat
from slide_sim.core._jit import njit

MAX_ITER = 60
WARM_ITER = 8
TOL = cat.TOL


def warm_size(n_loads: int) -> int:
    """Return the length of the warm-start block for ``n_loads`` loads."""
    return 3 * n_loads + 3


@njit
def _points(xs, fs, m, span, h, px, pz):
    """Fill the N + 2 points A, loads, B (x, z up) from the loads' (a, f)."""
    px[0] = 0.0
    pz[0] = 0.0
    for i in range(m):
        px[i + 1] = xs[i]
        pz[i + 1] = -fs[i]
    px[m + 1] = span
    pz[m + 1] = -h


@njit
def _residual(x, m, L, EA, w, px, pz, r):
    """Fill the residual r (3m + 2) at the unknowns x; return its scaled max norm."""
    last = L
    for k in range(m):
        last -= x[2 * (m + 1) + k]
    t_prev = 0.0
    scale = 0.0
    for k in range(m + 1):
        s_k = x[2 * (m + 1) + k] if k < m else last
        H, V0 = x[2 * k], x[2 * k + 1]
        X, Z, _, _, _, _, _, _, V1, T0, T1 = cat.segment(H, V0, s_k, w, EA)
        r[2 * k] = X - (px[k + 1] - px[k])
        r[2 * k + 1] = Z - (pz[k + 1] - pz[k])
        if k > 0:
            r[2 * (m + 1) + k - 1] = t_prev - T0
        t_prev = T1
        scale = max(scale, T0, T1)
    scale += w * L
    norm = 0.0
    for k in range(2 * (m + 1)):
        norm = max(norm, abs(r[k]) / L)
    for k in range(m):
        norm = max(norm, abs(r[2 * (m + 1) + k]) / scale)
    return norm


@njit
def _jacobian(x, m, L, EA, w, J):
    """Fill the Jacobian of :func:`_residual` at x into J, row by row (``J[i * n + j]``)."""
    n = 3 * m + 2
    for i in range(n * n):
        J[i] = 0.0
    last = L
    for k in range(m):
        last -= x[2 * (m + 1) + k]
    for k in range(m + 1):
        s_k = x[2 * (m + 1) + k] if k < m else last
        H, V0 = x[2 * k], x[2 * k + 1]
        _, _, xh, xv, xl, zh, zv, zl, V1, T0, T1 = cat.segment(H, V0, s_k, w, EA)
        J[(2 * k) * n + 2 * k] = xh
        J[(2 * k) * n + 2 * k + 1] = xv
        J[(2 * k + 1) * n + 2 * k] = zh
        J[(2 * k + 1) * n + 2 * k + 1] = zv
        # The length s_k: its own unknown, or (the last) minus all the others.
        if k < m:
            J[(2 * k) * n + 2 * (m + 1) + k] = xl
            J[(2 * k + 1) * n + 2 * (m + 1) + k] = zl
        else:
            for j in range(m):
                J[(2 * k) * n + 2 * (m + 1) + j] = -xl
                J[(2 * k + 1) * n + 2 * (m + 1) + j] = -zl
        # Tension rows: row (k - 1) gets -dT0_k; row k gets +dT1_k.
        if k > 0:
            row = 2 * (m + 1) + k - 1
            J[(row) * n + 2 * k] -= H / T0
            J[(row) * n + 2 * k + 1] -= V0 / T0
        if k < m:
            row = 2 * (m + 1) + k
            J[(row) * n + 2 * k] += H / T1
            J[(row) * n + 2 * k + 1] += V1 / T1
            dl = w * V1 / T1
            if k < m:
                J[(row) * n + 2 * (m + 1) + k] += dl


@njit
def _lin_solve(A, b, n):
    """Solve A x = b in place, A row by row (``A[i * n + j]``); False if it is singular.

    Gaussian elimination with partial pivoting.
    """
    for c in range(n):
        p = c
        best = abs(A[c * n + c])
        for r in range(c + 1, n):
            if abs(A[r * n + c]) > best:
                best = abs(A[r * n + c])
                p = r
        if not best > 0.0:
            return False
        if p != c:
            for j in range(n):
                A[c * n + j], A[p * n + j] = A[p * n + j], A[c * n + j]
            b[c], b[p] = b[p], b[c]
        for r in range(c + 1, n):
            f = A[r * n + c] / A[c * n + c]
            if f != 0.0:
                for j in range(c, n):
                    A[r * n + j] -= f * A[c * n + j]
                b[r] -= f * b[c]
    for c in range(n - 1, -1, -1):
        acc = b[c]
        for j in range(c + 1, n):
            acc -= A[c * n + j] * b[j]
        b[c] = acc / A[c * n + c]
    return True


@njit
def _newton(x, m, L, EA, w, px, pz, max_iter, damped, sc):
    """Newton on the segment equations from x (in place); iterations, or -1 on failure.

    ``sc`` is scratch of :func:`scratch_size` floats (no allocation inside the rhs).
    """
    n = 3 * m + 2
    r = sc[0:n]
    trial = sc[n:2 * n]
    rt = sc[2 * n:3 * n]
    J = sc[3 * n:3 * n + n * n]
    for it in range(max_iter):
        r0 = _residual(x, m, L, EA, w, px, pz, r)
        if not math.isfinite(r0):
            return -1
        _jacobian(x, m, L, EA, w, J)
        for i in range(n):
            r[i] = -r[i]
        if not _lin_solve(J, r, n):
            return -1
        scale = w * L
        for k in range(m + 1):
            scale = max(scale, abs(x[2 * k]), abs(x[2 * k + 1]))
        step = 0.0
        for k in range(2 * (m + 1)):
            step = max(step, abs(r[k]) / scale)
        for k in range(m):
            step = max(step, abs(r[2 * (m + 1) + k]) / L)
        if not math.isfinite(step):
            return -1
        lam = 1.0
        # Keep every unstretched length positive.
        for _ in range(60):
            total = 0.0
            ok = True
            for k in range(m):
                s_new = x[2 * (m + 1) + k] + lam * r[2 * (m + 1) + k]
                total += s_new
                if s_new <= 0.0:
                    ok = False
            if ok and total < L:
                break
            lam *= 0.5
        if not damped and step * lam > 0.1:
            return -1
        if damped and step * lam > 1e-3:
            for _ in range(12):
                for i in range(n):
                    trial[i] = x[i] + lam * r[i]
                if _residual(trial, m, L, EA, w, px, pz, rt) < r0:
                    break
                lam *= 0.5
        for i in range(n):
            x[i] += lam * r[i]
        if lam == 1.0 and step < TOL:
            return it + 1
    return -1


def scratch_size(n_loads: int) -> int:
    """Return the scratch :func:`solve` needs for ``n_loads`` loads."""
    n = 3 * n_loads + 2
    return 4 * n + n * n + 2 * (n_loads + 2)


@njit
def solve(xs, fs, m, span, h, L, EA, w, ws, o, sc):
    """Solve the cable through the m loads at (xs[i], fs[i]) (f down, in order along a).

    The warm start is ``ws[o:o + 3m + 3]`` (the unknowns, then a flag), overwritten with the
    solution; ``sc`` is scratch of ``scratch_size(m)`` floats or more.  Returns the Newton
    iterations, or -1 (the flag cleared).
    """
    n = 3 * m + 2
    base = 3 * n + n * n
    x = sc[base:base + n]
    px = sc[base + n:base + n + m + 2]
    pz = sc[base + n + m + 2:base + n + 2 * (m + 2)]
    _points(xs, fs, m, span, h, px, pz)
    if ws[o + n] != 0.0:
        for i in range(n):
            x[i] = ws[o + i]
        it = _newton(x, m, L, EA, w, px, pz, WARM_ITER, False, sc)
        if it >= 0:
            for i in range(n):
                ws[o + i] = x[i]
            return it
    # Cold: the massless split in proportion to the chords, each segment from its guess.
    chords = 0.0
    for k in range(m + 1):
        chords += math.hypot(px[k + 1] - px[k], pz[k + 1] - pz[k])
    for k in range(m + 1):
        c = math.hypot(px[k + 1] - px[k], pz[k + 1] - pz[k])
        s_k = L * c / chords if chords > 0.0 else L / (m + 1)
        if k < m:
            x[2 * (m + 1) + k] = s_k
        H, V0 = cat._guess(px[k + 1] - px[k], pz[k + 1] - pz[k], s_k, w, EA)
        x[2 * k] = H
        x[2 * k + 1] = V0
    it = _newton(x, m, L, EA, w, px, pz, MAX_ITER, True, sc)
    if it < 0:
        ws[o + n] = 0.0
        return -1
    for i in range(n):
        ws[o + i] = x[i]
    ws[o + n] = 1.0
    return it


@njit
def split(ws, o, m, L):
    """Return the last segment's unstretched length ``L - sum s_k`` of a solution."""
    last = L
    for k in range(m):
        last -= ws[o + 2 * (m + 1) + k]
    return last


@njit
def load_forces(ws, o, m, L, w, fa, ff):
    """Fill the cable's force on each load, (F_a, F_f) with f down; return T_max.

    Load i joins segment i (its end, force ``-(H_i, V1_i)``, z up) and segment i + 1 (its
    start, force ``+(H, V0)``).  ``T_max``: the largest tension, at a support or a load.
    """
    t_max = 0.0
    for i in range(m + 1):
        s_k = ws[o + 2 * (m + 1) + i] if i < m else split(ws, o, m, L)
        H, V0 = ws[o + 2 * i], ws[o + 2 * i + 1]
        V1 = V0 + w * s_k
        t_max = max(t_max, math.hypot(H, V0), math.hypot(H, V1))
        if i < m:
            fa[i] = -H
            ff[i] = V1
        if i > 0:
            fa[i - 1] += H
            ff[i - 1] -= V0
    return t_max


@njit
def load_tensions(ws, o, m, L, w, out):
    """Fill the tension at each load (continuous there), N."""
    for i in range(m):
        H, V0 = ws[o + 2 * i], ws[o + 2 * i + 1]
        V1 = V0 + w * ws[o + 2 * (m + 1) + i]
        out[i] = math.hypot(H, V1)


@njit
def support_forces(ws, o, m, L, w):
    """Return the cable's forces on A and B, world frame (x, z up): ``(Ax, Az, Bx, Bz)``."""
    H0, V00 = ws[o], ws[o + 1]
    Hn, V0n = ws[o + 2 * m], ws[o + 2 * m + 1]
    V1n = V0n + w * split(ws, o, m, L)
    return H0, V00, -Hn, -V1n


@njit
def cable_energy(ws, o, m, L, EA, w, fs):
    """Elastic plus gravitational energy (A at height 0) of a solved cable, J."""
    total = 0.0
    z0 = 0.0
    for k in range(m + 1):
        s_k = ws[o + 2 * (m + 1) + k] if k < m else split(ws, o, m, L)
        total += cat.segment_energy(ws[o + 2 * k], ws[o + 2 * k + 1], s_k, w, EA) + w * s_k * z0
        if k < m:
            z0 = -fs[k]
    return total

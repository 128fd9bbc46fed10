"""A cable with weight: the quasi-static elastic catenary under a sliding trolley.

At every instant both cable segments, support A to trolley and support B to trolley, hang in
static equilibrium under their own weight ``w = mu g`` per unstretched metre with the trolley
as their shared end (Irvine, *Cable Structures*, MIT Press 1981, ch. 2: the elastic
catenary).  The trolley's wheels are frictionless, so the unstretched length ``L`` splits into
``s1 + s2`` where the tension is continuous at the trolley; the horizontal components may
differ (in motion the trolley carries a horizontal force).  The equations are in
``docs/model.md``, section "Cable with weight".

One segment, from its support (``s = 0``) to the trolley (``s = L0``), in a local frame with
``x`` horizontal and ``z`` UP: the internal force is ``(H, V(s))`` with ``V = V0 + w s``,
``T = sqrt(H^2 + V^2)``, and the end lies at (Irvine's eqs. for the elastic catenary)

    X = H L0/EA + (H/w) [asinh(V1/|H|) - asinh(V0/|H|)]
    Z = (T1 - T0)/w + L0 (V0 + w L0/2)/EA

``H`` is signed (the segment from B runs toward -x), which also lets the trolley pass a
support.  Both are written in forms without the ``1/w`` cancellation (see ``segment``), so
they hold down to ``w = 0``, where they are the straight elastic segment of the massless model.

The unknowns ``(H1, V0_1, H2, V0_2, s1)`` solve five equations: the two end points at the
trolley and ``T1(L0) = T2(L0)``.  The solution is the minimiser of the cable's gravitational
plus elastic energy over the shape and the split, so by the envelope theorem the force the
segments pull the trolley with is minus the gradient of that energy: ``E + W`` stays an
invariant of the equations of motion.

The kernels are here; the installation (the unstretched length from a sag or a tension,
the static start) is ``core/installation.py`` and the read-out of the cable for the node
(anchor forces, shape) ``core/cable_readout.py``.

**Warm start.**  The rhs signature is ``rhs(t, y, P, U, dy)``; the last solution lives in the
packed array ``P`` after the table's slots (``dynamics.P_WARM``, layout ``W_*`` below, set to
"cold" by ``dynamics.pack``).  Each call starts Newton from it: 2-3 iterations per call when
the trolley moved little since the last call.  A failed warm start retries from a cold guess.
"""

import math

import numpy as np

from slide_sim.core._jit import njit

# Layout of the warm-start block: the last solution and whether it is valid.
W_H1, W_V1, W_H2, W_V2, W_S1, W_OK = range(6)
N_WARM = 6

MAX_ITER = 60
# A warm start that needs more iterations than this, or damping, is too far away (a long or
# rejected integrator step, or the trolley circling a support): solve cold instead.
WARM_ITER = 8
# Newton stops after a step below this (relative to the tension and the length scale): the
# convergence is quadratic, so the error left is of order TOL**2, at rounding level.  From a
# warm start this takes 2 iterations a call on average (1e-10 took 2.7, with no gain in E + W).
TOL = 1e-7


def cold_warm_start() -> np.ndarray:
    """Return a warm-start block that says "no solution yet" (solve from a cold guess)."""
    return np.zeros(N_WARM)


@njit
def _asinhc(z):
    """``asinh(z)/z``, 1 at z = 0 (math.asinh is accurate to the last bit at small z)."""
    if z == 0.0:
        return 1.0
    return math.asinh(z) / z


@njit
def segment(H, V0, L0, w, EA):
    """End point of an elastic catenary segment and its derivatives.

    ``H`` horizontal and ``V0`` vertical force at the start (z up), ``L0`` unstretched length,
    ``w`` weight per unstretched metre.  Returns
    ``(X, Z, X_H, X_V, X_L, Z_H, Z_V, Z_L, V1, T0, T1)``, with ``X_H = dX/dH`` etc.  The
    Jacobian ``d(X, Z)/d(H, V0)`` is symmetric (a Hessian of the complementary energy).
    """
    V1 = V0 + w * L0
    T0 = math.sqrt(H * H + V0 * V0)
    T1 = math.sqrt(H * H + V1 * V1)
    nan = math.nan
    if T0 == 0.0 or T1 == 0.0:
        return nan, nan, nan, nan, nan, nan, nan, nan, V1, T0, T1
    vs = V0 + V1
    # (T1 - T0)/w = (V1^2 - V0^2)/(w (T0 + T1)) = L0 (V0 + V1)/(T0 + T1): no cancellation.
    zc = L0 * vs / (T0 + T1)
    if V0 * V1 >= 0.0:
        # V at both ends on the same side: asinh(a) - asinh(b) = asinh(a sqrt(1+b^2) -
        # b sqrt(1+a^2)), whose argument is w L0 q, q = (V0 + V1)/(V1 T0 + V0 T1).
        den = V1 * T0 + V0 * T1
        q = vs / den if den != 0.0 else 1.0 / T0
        xc_h = L0 * q * _asinhc(w * L0 * q)  # x_cat / H
        dd = H * H * L0 * q / (T0 * T1)      # (V1/T1 - V0/T0)/w
    else:
        # A sag point inside the segment: both asinh terms add, no cancellation (w > 0).
        ah = abs(H)
        if ah > 0.0:
            xc_h = (math.asinh(V1 / ah) - math.asinh(V0 / ah)) / w
        else:
            xc_h = nan
        dd = (V1 / T1 - V0 / T0) / w
    X = H * L0 / EA + H * xc_h
    Z = zc + L0 * (V0 + 0.5 * w * L0) / EA
    x_v = -H * L0 * vs / (T0 * T1 * (T0 + T1))
    x_h = L0 / EA + xc_h - dd
    z_v = dd + L0 / EA
    x_l = H / EA + H / T1
    z_l = V1 / T1 + V1 / EA
    return X, Z, x_h, x_v, x_l, x_v, z_v, z_l, V1, T0, T1


@njit
def segment_energy(H, V0, L0, w, EA):
    """Elastic plus gravitational energy of a segment, gravity relative to its start, J.

    From the equilibrium ``dT/ds = (0, w)`` by parts: ``w int z ds = H X + Z V1 - int N ds -
    2 U``, so ``Pi = U + w int z ds = H X + Z V1 - int N ds - U`` with the elastic energy
    ``U = int N^2/(2 EA) ds`` and ``int N ds = ((V1 T1 - V0 T0)/w + H x_cat)/2``.
    """
    X, Z, _, _, _, _, _, _, V1, T0, T1 = segment(H, V0, L0, w, EA)
    u_el = L0 / (2.0 * EA) * (H * H + V0 * V0 + V0 * w * L0 + w * w * L0 * L0 / 3.0)
    if V0 * V1 >= 0.0:
        den = V1 * T1 + V0 * T0
        vt = L0 * (V0 + V1) * (H * H + V0 * V0 + V1 * V1) / den if den != 0.0 else L0 * T0
    else:
        vt = (V1 * T1 - V0 * T0) / w
    x_cat = X - H * L0 / EA
    int_n = 0.5 * (vt + H * x_cat)
    return H * X + Z * V1 - int_n - u_el


@njit
def _guess(dx, dz, L0, w, EA):
    """Return a cold starting point (H, V0) for a segment spanning (dx, dz)."""
    chord = math.sqrt(dx * dx + dz * dz)
    sgn = 1.0 if dx >= 0.0 else -1.0
    adx = abs(dx)
    if L0 < chord:
        t = EA * (chord - L0) / L0 + 0.5 * w * L0
        H = sgn * t * adx / chord
    else:
        # The usual start for an inextensible catenary (a parabola's): H = w |dx| / (2 lam).
        lam = math.sqrt(max(3.0 * ((L0 * L0 - dz * dz) / max(adx * adx, 1e-300) - 1.0), 1e-4))
        H = sgn * max(w * adx / (2.0 * lam), 1e-9 * (w * L0 + 1.0))
    V0 = (H * dz / dx if adx > 0.0 else 0.0) - 0.5 * w * L0
    return H, V0


@njit
def solve(a, f, span, h, L, EA, w, ws, o):
    """Solve both segments for the trolley at (a, f) (``f`` down); warm start in ``ws[o:]``.

    ``ws[o + W_*]`` holds the last solution; it is read as the starting point when
    ``ws[o + W_OK]`` is set and overwritten with the new solution.  Returns the number of
    Newton iterations, or -1 if it did not converge (then ``ws[o + W_OK]`` is cleared).
    """
    if ws[o + W_OK] != 0.0:
        n = _newton(a, f, span, h, L, EA, w, ws, o, WARM_ITER, False)
        if n >= 0:
            return n
    # Cold: the massless split, and each segment from its own guess.
    l1 = math.sqrt(a * a + f * f)
    l2 = math.sqrt((span - a) ** 2 + (h - f) ** 2)
    s1 = L * l1 / (l1 + l2) if l1 + l2 > 0.0 else 0.5 * L
    ws[o + W_H1], ws[o + W_V1] = _guess(a, -f, s1, w, EA)
    ws[o + W_H2], ws[o + W_V2] = _guess(a - span, h - f, L - s1, w, EA)
    ws[o + W_S1] = s1
    n = _newton(a, f, span, h, L, EA, w, ws, o, MAX_ITER, True)
    if n < 0:
        n = _from_unloaded(a, f, span, h, L, EA, w, ws, o)
    ws[o + W_OK] = 1.0 if n >= 0 else 0.0
    return n


@njit
def _from_unloaded(a, f, span, h, L, EA, w, ws, o):
    """Solve cold by a continuation from the unloaded cable (the last resort of ``solve``).

    The massless guess misses on a slack cable (L well above the chord) with the trolley
    near a support.  The unloaded cable split at the point above ``a`` solves the equations
    exactly with the trolley at that point's height; from there the trolley is moved to
    ``f`` in more and shorter steps until every step converges from the one before.
    """
    if not (0.0 < a < span and w > 0.0):
        return -1
    H, V0, n = unloaded(span, h, L, EA, w)
    if n < 0:
        return -1
    s, z = point_at(H, V0, L, w, EA, a)
    if not (0.0 < s < L and math.isfinite(z)):
        return -1
    f_u = -z
    parts = 1
    while parts <= 256:
        ws[o + W_H1], ws[o + W_V1] = H, V0
        ws[o + W_H2], ws[o + W_V2] = -H, -(V0 + w * L)
        ws[o + W_S1] = s
        total = 0
        for j in range(1, parts + 1):
            fj = f if j == parts else f_u + (f - f_u) * j / parts
            n = _newton(a, fj, span, h, L, EA, w, ws, o, MAX_ITER, True)
            if n < 0:
                break
            total += n
        else:
            return total
        parts *= 4
    return -1


@njit
def _residual(a, f, span, h, L, EA, w, H1, V01, H2, V02, s1, scale_t):
    """Scaled residual norm of the five equations (for the line search)."""
    X1, Z1, _, _, _, _, _, _, V11, _, T1e = segment(H1, V01, s1, w, EA)
    X2, Z2, _, _, _, _, _, _, V12, _, T2e = segment(H2, V02, L - s1, w, EA)
    r = max(abs(X1 - a), abs(Z1 + f), abs(X2 - (a - span)), abs(Z2 - (h - f))) / L
    return max(r, abs(T1e - T2e) / scale_t)


@njit
def _newton(a, f, span, h, L, EA, w, ws, o, max_iter, damped):
    """Newton on the five equations by block elimination; -1 on failure.

    ``damped``: backtrack on the residual while far from the solution (a cold start); without
    it a step that would need damping fails at once (a warm start that far is no better than
    a cold one, and the cold one is cheaper than a long damped walk).  On failure ``ws`` is
    left as it was.
    """
    H1, V01, H2, V02, s1 = ws[o + W_H1], ws[o + W_V1], ws[o + W_H2], ws[o + W_V2], ws[o + W_S1]
    dx1, dz1 = a, -f
    dx2, dz2 = a - span, h - f
    for it in range(max_iter):
        s2 = L - s1
        X1, Z1, xh1, xv1, xl1, zh1, zv1, zl1, V11, _, T1e = segment(H1, V01, s1, w, EA)
        X2, Z2, xh2, xv2, xl2, zh2, zv2, zl2, V12, _, T2e = segment(H2, V02, s2, w, EA)
        r1x, r1z = X1 - dx1, Z1 - dz1
        r2x, r2z = X2 - dx2, Z2 - dz2
        r5 = T1e - T2e
        det1 = xh1 * zv1 - xv1 * zh1
        det2 = xh2 * zv2 - xv2 * zh2
        if not (det1 != 0.0 and det2 != 0.0 and T1e > 0.0 and T2e > 0.0):
            return -1
        # Segment 1: J1 dp1 + c1 ds = -R1 with c1 = d(X1, Z1)/ds1 -> dp1 = a1 + b1 ds.
        a1h = -(zv1 * r1x - xv1 * r1z) / det1
        a1v = -(-zh1 * r1x + xh1 * r1z) / det1
        b1h = -(zv1 * xl1 - xv1 * zl1) / det1
        b1v = -(-zh1 * xl1 + xh1 * zl1) / det1
        # Segment 2: its length is L - s1, so c2 = -d(X2, Z2)/ds2.
        a2h = -(zv2 * r2x - xv2 * r2z) / det2
        a2v = -(-zh2 * r2x + xh2 * r2z) / det2
        b2h = (zv2 * xl2 - xv2 * zl2) / det2
        b2v = (-zh2 * xl2 + xh2 * zl2) / det2
        # Tension continuity: g1 . dp1 - g2 . dp2 + d ds = -r5.
        g1h, g1v = H1 / T1e, V11 / T1e
        g2h, g2v = H2 / T2e, V12 / T2e
        d = w * V11 / T1e + w * V12 / T2e
        den = g1h * b1h + g1v * b1v - g2h * b2h - g2v * b2v + d
        if den == 0.0:
            return -1
        ds = (-r5 - g1h * a1h - g1v * a1v + g2h * a2h + g2v * a2v) / den
        dH1, dV1 = a1h + b1h * ds, a1v + b1v * ds
        dH2, dV2 = a2h + b2h * ds, a2v + b2v * ds
        scale_t = max(T1e, T2e) + w * L
        step = max(abs(dH1), abs(dV1), abs(dH2), abs(dV2)) / scale_t
        step = max(step, abs(ds) / L)
        if not math.isfinite(step):
            return -1
        lam = 1.0
        # Keep both unstretched lengths positive.
        while s1 + lam * ds <= 0.0 or s1 + lam * ds >= L:
            lam *= 0.5
        if not damped and step * lam > 0.1:
            return -1
        if damped and step * lam > 1e-3:
            # Far from the solution (a cold start): backtrack on the residual.
            r0 = max(max(abs(r1x), abs(r1z), abs(r2x), abs(r2z)) / L, abs(r5) / scale_t)
            for _ in range(12):
                rt = _residual(a, f, span, h, L, EA, w, H1 + lam * dH1, V01 + lam * dV1,
                               H2 + lam * dH2, V02 + lam * dV2, s1 + lam * ds, scale_t)
                if rt < r0:
                    break
                lam *= 0.5
        H1 += lam * dH1
        V01 += lam * dV1
        H2 += lam * dH2
        V02 += lam * dV2
        s1 += lam * ds
        if lam == 1.0 and step < TOL:
            ws[o + W_H1], ws[o + W_V1], ws[o + W_H2], ws[o + W_V2] = H1, V01, H2, V02
            ws[o + W_S1] = s1
            ws[o + W_OK] = 1.0
            return it + 1
    return -1


@njit
def trolley_force(a, f, span, h, L, EA, w, ws, o):
    """Force of the heavy cable on the trolley at (a, f): ``(T_max, F_a, F_f)``, f down.

    ``T_max`` is the largest tension along the cable (at a support or at the trolley, since
    ``|V|`` is monotone along each segment).  NaN when the catenary cannot be solved, which
    the integrator reports as a non-finite state.
    """
    if solve(a, f, span, h, L, EA, w, ws, o) < 0:
        return math.nan, math.nan, math.nan
    H1, V01, H2, V02, s1 = ws[o + W_H1], ws[o + W_V1], ws[o + W_H2], ws[o + W_V2], ws[o + W_S1]
    V11 = V01 + w * s1
    V12 = V02 + w * (L - s1)
    # Each segment pulls its end with -(H, V1) (z up); f points down, so F_f = +V1.
    fa = -(H1 + H2)
    ff = V11 + V12
    t_r = math.sqrt(H1 * H1 + V11 * V11)
    t_a = math.sqrt(H1 * H1 + V01 * V01)
    t_b = math.sqrt(H2 * H2 + V02 * V02)
    return max(t_r, t_a, t_b), fa, ff


@njit
def cable_energy(a, f, span, h, L, EA, w, ws, o):
    """Gravitational (A at height 0) plus elastic energy of the heavy cable, J."""
    if solve(a, f, span, h, L, EA, w, ws, o) < 0:
        return math.nan
    H1, V01, H2, V02, s1 = ws[o + W_H1], ws[o + W_V1], ws[o + W_H2], ws[o + W_V2], ws[o + W_S1]
    s2 = L - s1
    # Segment 2 starts at B, which lies h below A.
    return segment_energy(H1, V01, s1, w, EA) + segment_energy(H2, V02, s2, w, EA) - w * s2 * h


# --- the unloaded cable and the installation (Python, once per parameter set) ------------

@njit
def unloaded(span, h, L, EA, w):
    """Solve the cable without a trolley from A to B: ``(H, V0, iterations)``.

    ``V0`` is the vertical force component at A (z up; negative: the cable pulls A down).
    """
    dx, dz = span, -h
    H, V0 = _guess(dx, dz, L, w, EA)
    for it in range(200):
        X, Z, xh, xv, _, zh, zv, _, _, T0, T1 = segment(H, V0, L, w, EA)
        rx, rz = X - dx, Z - dz
        det = xh * zv - xv * zh
        if not (det != 0.0 and math.isfinite(det)):
            return math.nan, math.nan, -1
        dH = -(zv * rx - xv * rz) / det
        dV = -(-zh * rx + xh * rz) / det
        lam = 1.0
        # Keep H on its side: the unloaded cable's horizontal force is > 0.
        while H + lam * dH <= 0.0:
            lam *= 0.5
        H += lam * dH
        V0 += lam * dV
        if lam == 1.0 and max(abs(dH), abs(dV)) < 1e-3 * TOL * (T0 + T1 + w * L):
            return H, V0, it + 1
    return math.nan, math.nan, -1


@njit
def point_at(H, V0, L0, w, EA, x):
    """Unstretched coordinate ``s`` and height ``z`` where a segment passes ``x`` (H != 0)."""
    s = L0 * x / max(segment(H, V0, L0, w, EA)[0], 1e-300)
    for _ in range(100):
        X, Z, _, _, xl, _, _, _, _, _, _ = segment(H, V0, s, w, EA)
        ds = (x - X) / xl
        s += ds
        if abs(ds) < 1e-13 * L0:
            break
    return s, segment(H, V0, s, w, EA)[1]

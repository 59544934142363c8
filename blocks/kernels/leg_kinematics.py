"""The compiled leg solver of kinematics.LegKinematics (paper §2, §7): inverse kinematics of
every leg and forward kinematics of the clamped angles, in one call.

The method, the conventions and the per-leg constants are those of
:class:`gaitflow.blocks.locomotion.kinematics.LegKinematics` (its docstring and
``_constants``); this is its arithmetic, operation for operation as the plain-Python solver
did it, so the answers are the same to the last bit. Square roots of sums of squares are
CPython's ``math.hypot`` (:func:`py_hypot`), not the C library's, for the same reason.
"""
from __future__ import annotations

import math

from gaitflow.blocks.kernels.jit import njit

_TINY = 1e-12
#: Below this distance [m] from the foot, the tip counts as on it (reach_error 0).
REACH_TOLERANCE = 1e-9
_SPLIT = 134217729.0      # 2^27 + 1: Veltkamp's split of a double into two halves
_DBL_MIN = 2.2250738585072014e-308

#: Columns of a leg's row of constants (LegKinematics._constants builds them).
(HIP, SIDE, BEND, NSEG, SPRAWLED, K1, LEN1, LEN2, LEN3, LEN_LAST, LO, HI, FAR, NEAR, TWO_LL, C12, C21, TWO_L1, TWO_L2,
 ARC, SEGMENTS) = (0, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 17, 22, 23, 24, 25, 26, 27, 28, 29, 33)
N_CONSTANTS = 37


@njit
def _square_parts(x):
    """x * x rounded and its exact rounding error (Dekker's product: what CPython's
    dl_mul gets from fma)."""
    z = x * x
    c = _SPLIT * x
    hi = c - (c - x)
    lo = x - hi
    return z, ((hi * hi - z) + 2.0 * hi * lo) + lo * lo


@njit
def py_hypot(a, b):
    """sqrt(a^2 + b^2) exactly as CPython's math.hypot of two floats (vector_norm in
    Modules/mathmodule.c): lossless scaling, exact squares, compensated sums and a
    differential correction of the square root."""
    a, b = abs(a), abs(b)
    m = a if a > b else b
    if math.isinf(a) or math.isinf(b):
        return math.inf
    if math.isnan(a) or math.isnan(b):
        return math.nan
    if m == 0.0:
        return m
    unscale = 1.0
    e = math.frexp(m)[1]
    if e < -1023:
        a, b, m, unscale = a / _DBL_MIN, b / _DBL_MIN, m / _DBL_MIN, _DBL_MIN
        e = math.frexp(m)[1]
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (a, b):
        hi, lo = _square_parts(v * scale)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _square_parts(h)
    s = csum - hi
    frac2 += (csum - s) - hi
    csum = s
    frac1 -= lo
    x = csum - 1.0 + (frac1 + frac2)
    h += x / (2.0 * h)
    return unscale * (h / scale)


@njit
def _unit(x):
    """x clamped to [-1, 1] (an acos argument)."""
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@njit
def _clamp(v, a, b):
    """v clamped to [a, b] (a when v < a, b when v > b)."""
    return a if v < a else (b if v > b else v)


@njit
def _wrap(a):
    """An angle in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit
def _arc(bP, DP, X, Z, a_last, k):
    """A 4-segment leg's upper three segments to the tarsus joint P (at distance DP and
    angle bP from the hip): knee = ankle = theta, cos theta the larger root of
    A c^2 + B c + C = DP^2 (straight beyond reach, folded to the least distance short of
    it). Returns (hip_pitch, knee, ankle, paw) before the clamping."""
    bend, L1, L2, L3, Ll = k[BEND], k[LEN1], k[LEN2], k[LEN3], k[LEN_LAST]
    A, B, C, c_min = k[ARC], k[ARC + 1], k[ARC + 2], k[ARC + 3]
    q = C - DP * DP
    disc = B * B - 4.0 * A * q
    c = (-B + math.sqrt(disc)) / (2.0 * A) if disc > 0.0 else c_min
    c = min(max(c, c_min), 1.0)
    theta = bend * math.acos(c)
    alpha = math.atan2(L2 * math.sin(theta) + L3 * math.sin(2.0 * theta),
                       L1 + L2 * c + L3 * math.cos(2.0 * theta))
    a1 = bP - alpha
    lo, hi = k[LO], k[HI]
    if lo <= a1 <= hi:
        return a1, theta, theta, a_last - a1 - 2.0 * theta
    # the hip at its limit: the second and third segments reach P from the knee
    a1 = min(max(a1, lo), hi)
    PX, PZ = X - Ll * math.sin(a_last) - L1 * math.sin(a1), Z - Ll * math.cos(a_last) - L1 * math.cos(a1)
    DK = max(py_hypot(PX, PZ), _TINY)
    g2 = math.acos(_unit((DK * DK + L2 * L2 - L3 * L3) / (2.0 * L2 * DK)))
    d2 = math.acos(_unit((DK * DK + L3 * L3 - L2 * L2) / (2.0 * L3 * DK)))
    a2 = math.atan2(PX, PZ) - bend * g2
    a3 = a2 + bend * (g2 + d2)
    return a1, _wrap(a2 - a1), a3 - a2, _wrap(a_last - a3)


@njit
def _hip_at_limit(j0, X, Z, k):
    """A 2- or 3-segment leg whose hip would leave its range: the hip stays at its limit
    and the segments below it reach for the foot on their own. On a 3-segment leg the
    paw joint bends against the middle joint (the zig-zag of a hind leg) and the foot
    is often still reached; a 2-segment leg aims its lower segment at the foot.
    Returns (hip_pitch, knee, paw) before the clamping to the limits."""
    bend, L1, L2, L3, two_L3 = k[BEND], k[LEN1], k[LEN2], k[LEN_LAST], k[TWO_LL]
    a1 = min(max(j0, k[LO]), k[HI])
    KX = X - L1 * math.sin(a1)                  # knee -> foot, in the leg plane
    KZ = Z - L1 * math.cos(a1)
    DK = max(py_hypot(KX, KZ), _TINY)
    bK = math.atan2(KX, KZ)
    g2 = math.acos(_unit((L2 * L2 + DK * DK - L3 * L3) / (2.0 * L2 * DK)))
    d2 = math.acos(_unit((L3 * L3 + DK * DK - L2 * L2) / (two_L3 * DK)))
    s = -bend
    a2 = bK - s * g2
    return a1, _wrap(a2 - a1), s * (g2 + d2) * (1.0 if k[NSEG] == 3.0 else 0.0)


@njit
def solve_legs(K, p_W, c, R, joints, points, errors):
    """Fill joints (n, S + 1), points (n, S + 1, 3) and reach_error (n) for the feet
    p_W (n, 3) of a body at c (3) with rotation R (3, 3); K (n, N_CONSTANTS): each
    leg's constants. The steps: LegKinematics' docstring."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = (R[0, 0], R[0, 1], R[0, 2], R[1, 0], R[1, 1], R[1, 2],
                                                   R[2, 0], R[2, 1], R[2, 2])
    cx, cy, cz = c[0], c[1], c[2]
    width = joints.shape[1]
    for i in range(p_W.shape[0]):
        k = K[i]
        px, py, pz = p_W[i, 0], p_W[i, 1], p_W[i, 2]
        hx, hy, hz, side, bend, k1 = k[HIP], k[HIP + 1], k[HIP + 2], k[SIDE], k[BEND], k[K1]
        nseg = int(k[NSEG])
        Ll = k[LEN_LAST]
        ex, ey, ez = px - cx, py - cy, pz - cz           # body frame, from the hip
        dx = ex * r00 + ey * r10 + ez * r20 - hx
        dy = ex * r01 + ey * r11 + ez * r21 - hy
        dz = ex * r02 + ey * r12 + ez * r22 - hz
        if k[SPRAWLED] != 0.0:      # the vertical plane through the hip and the foot
            rot = math.atan2(dx, side * dy)
            rot = k[LO + 1] if rot < k[LO + 1] else (k[HI + 1] if rot > k[HI + 1] else rot)
            sy, cyw = math.sin(rot), math.cos(rot)
            u0, u1, u2, w0, w1, w2 = sy, side * cyw, 0.0, 0.0, 0.0, -1.0
            X, Z = sy * dx + side * cyw * dy, 0.0 - dz
            a_down = math.atan2(-(r20 * sy + r21 * side * cyw), r22)
        else:                       # the fore-aft plane, rolled sideways
            rot = side * math.atan2(dy, 0.0 - dz)                         # (0.0 - dz: no -0.0)
            rot = k[LO + 1] if rot < k[LO + 1] else (k[HI + 1] if rot > k[HI + 1] else rot)
            phi = side * rot
            sp, cp = math.sin(phi), math.cos(phi)
            u0, u1, u2, w0, w1, w2 = 1.0, 0.0, 0.0, 0.0, sp, -cp
            X, Z = dx, sp * dy - cp * dz                 # Z along the leg plane's down axis
            a_down = math.atan2(-r20, cp * r22 - sp * r21)   # the world's down in the leg plane
        D = py_hypot(X, Z)
        beta = math.atan2(X, Z)

        # last segment (3 and 4 segments): the rule, then turned toward beta if out of reach
        dev = k1 * (beta - a_down)
        Dt = max(D, _TINY) * k[TWO_LL]
        dev_max = math.acos(_unit((D * D - k[FAR]) / Dt))
        dev_min = min(math.acos(_unit((D * D - k[NEAR]) / Dt)), dev_max)
        a_last = beta + math.copysign(min(max(abs(dev), dev_min), dev_max), dev)
        PX = X - Ll * math.sin(a_last)                   # Ll = 0 on 2-segment legs
        PZ = Z - Ll * math.cos(a_last)

        # the upper segments, hip -> P
        DP = max(py_hypot(PX, PZ), _TINY)
        bP = math.atan2(PX, PZ)
        j4 = 0.0
        if nseg == 4:
            j0, j2, j3, j4 = _arc(bP, DP, X, Z, a_last, k)
        else:
            gam = math.acos(_unit((DP * DP + k[C12]) / (k[TWO_L1] * DP)))
            dlt = math.acos(_unit((DP * DP + k[C21]) / (k[TWO_L2] * DP)))
            j0 = bP - bend * gam
            j2 = bend * (gam + dlt)
            j3 = (a_last - j0 - j2) * (1.0 if nseg == 3 else 0.0)
            if j0 < k[LO] or j0 > k[HI]:
                j0, j2, j3 = _hip_at_limit(j0, X, Z, k)
        # clamped to the limits (a tuple, not an array: nothing to allocate)
        q = (_clamp(j0, k[LO], k[HI]), _clamp(rot, k[LO + 1], k[HI + 1]), _clamp(j2, k[LO + 2], k[HI + 2]),
             _clamp(j3, k[LO + 3], k[HI + 3]), _clamp(j4, k[LO + 4], k[HI + 4]))
        for m in range(width):
            joints[i, m] = q[m]

        # forward kinematics of the clamped angles (body frame, then world)
        x, y, z = hx, hy, hz
        tx, ty, tz = r00 * x + r01 * y + r02 * z + cx, r10 * x + r11 * y + r12 * z + cy, r20 * x + r21 * y + r22 * z + cz
        points[i, 0, 0], points[i, 0, 1], points[i, 0, 2] = tx, ty, tz
        a = 0.0
        for s in range(nseg):   # a segment's angle: the joints' sum (hip_pitch, then from the knee down)
            L = k[SEGMENTS + s]
            a += q[s + 1 if s > 0 else 0]
            sa, ca = math.sin(a) * L, math.cos(a) * L
            x, y, z = x + sa * u0 + ca * w0, y + sa * u1 + ca * w1, z + sa * u2 + ca * w2
            tx = r00 * x + r01 * y + r02 * z + cx
            ty = r10 * x + r11 * y + r12 * z + cy
            tz = r20 * x + r21 * y + r22 * z + cz
            points[i, s + 1, 0], points[i, s + 1, 1], points[i, s + 1, 2] = tx, ty, tz
        for s in range(nseg + 1, width):      # padded with the tip
            points[i, s, 0], points[i, s, 1], points[i, s, 2] = tx, ty, tz
        err = math.sqrt((tx - px) ** 2 + (ty - py) ** 2 + (tz - pz) ** 2)
        errors[i] = 0.0 if err < REACH_TOLERANCE else err

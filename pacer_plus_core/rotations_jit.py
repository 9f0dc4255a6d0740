"""``rotations`` for one quaternion or vector at a time, compiled (numba), for kernels that loop over frames.

Quaternions are tuples ``(w, x, y, z)`` and vectors ``(x, y, z)`` (tuples live on the stack: a
kernel that works on them allocates nothing); ``quat(a, i)`` and ``vec(a, i)`` read row ``i`` of an
array. Each function is the ``rotations`` function of the same name written out for one element,
its floating-point operations in the same order: products and sums give the same bits as the numpy
version, and the trigonometric functions are the C library's (numpy's vectorised ones can differ
in the last bit).
"""

from __future__ import annotations

import math

import numba

_EPS = 1e-9  # as ``rotations``

# ``# pragma: no cover``: coverage does not see compiled code.


@numba.njit(cache=True, nogil=True)
def quat(a, i):  # pragma: no cover
    """Row ``i`` of an ``(N, 4)`` array as a quaternion tuple."""
    return (a[i, 0], a[i, 1], a[i, 2], a[i, 3])


@numba.njit(cache=True, nogil=True)
def vec(a, i):  # pragma: no cover
    """Row ``i`` of an ``(N, 3)`` array as a vector tuple."""
    return (a[i, 0], a[i, 1], a[i, 2])


@numba.njit(cache=True, nogil=True)
def quat_mul(a, b):  # pragma: no cover
    """Hamilton product ``a * b``."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)  # fmt: skip


@numba.njit(cache=True, nogil=True)
def quat_apply(q, v):  # pragma: no cover
    """``v`` rotated by ``q``."""
    w, x, y, z = q
    vx, vy, vz = v
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx))


@numba.njit(cache=True, nogil=True)
def quat_conjugate(q):  # pragma: no cover
    """The conjugate (the inverse of a unit quaternion)."""
    return (q[0], -q[1], -q[2], -q[3])


@numba.njit(cache=True, nogil=True)
def quat_normalize(q):  # pragma: no cover
    """The unit quaternion of ``q``; the identity for a zero one."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n > _EPS:
        d = max(n, _EPS)
        return (q[0] / d, q[1] / d, q[2] / d, q[3] / d)
    return (1.0, 0.0, 0.0, 0.0)


@numba.njit(cache=True, nogil=True)
def quat_from_axis_angle(v):  # pragma: no cover
    """The quaternion of rotation vector ``v`` (axis * angle)."""
    angle = norm(v)
    half = 0.5 * angle
    scale = math.sin(half) / max(angle, _EPS) if angle > 1e-6 else 0.5 - angle**2 / 48.0
    return (math.cos(half), v[0] * scale, v[1] * scale, v[2] * scale)


@numba.njit(cache=True, nogil=True)
def quat_to_axis_angle(q):  # pragma: no cover
    """The rotation vector of ``q``, angle in [0, pi]."""
    q = quat_normalize(q)
    if q[0] < 0:
        q = (-q[0], -q[1], -q[2], -q[3])
    s = norm((q[1], q[2], q[3]))
    angle = 2.0 * math.atan2(s, q[0])
    scale = angle / max(s, _EPS) if s > 1e-6 else 2.0 / max(q[0], _EPS)
    return (q[1] * scale, q[2] * scale, q[3] * scale)


@numba.njit(cache=True, nogil=True)
def quat_slerp(a, b, t):  # pragma: no cover
    """Spherical interpolation from ``a`` (t = 0) to ``b`` (t = 1) along the short arc."""
    a, b = quat_normalize(a), quat_normalize(b)
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
    if dot < 0:
        b = (-b[0], -b[1], -b[2], -b[3])
    dot = abs(dot)
    theta = math.acos(min(max(dot, -1.0), 1.0))
    sin_theta = math.sin(theta)
    if sin_theta < 1e-6:
        wa, wb = 1.0 - t, t
    else:
        wa, wb = math.sin((1.0 - t) * theta) / sin_theta, math.sin(t * theta) / sin_theta
    return quat_normalize((wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2],
                           wa * a[3] + wb * b[3]))  # fmt: skip


@numba.njit(cache=True, nogil=True)
def quat_to_euler_xyz(q):  # pragma: no cover
    """Intrinsic x-y-z angles ``(a, b, c)`` with ``Rx(a) Ry(b) Rz(c) = R(q)``; c = 0 at gimbal lock."""
    w, x, y, z = quat_normalize(q)
    m01, m02 = 2 * (x * y - w * z), 2 * (x * z + w * y)
    m00, m11 = 1 - 2 * (y * y + z * z), 1 - 2 * (x * x + z * z)
    m12, m21, m22 = 2 * (y * z - w * x), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    sb = min(max(m02, -1.0), 1.0)
    if abs(sb) > 1.0 - 1e-9:
        return (math.atan2(m21, m11), math.asin(sb), 0.0)
    return (math.atan2(-m12, m22), math.asin(sb), math.atan2(-m01, m00))


@numba.njit(cache=True, nogil=True)
def norm(v):  # pragma: no cover
    """Length of a 3-vector."""
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@numba.njit(cache=True, nogil=True)
def dot(a, b):  # pragma: no cover
    """Dot product of 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@numba.njit(cache=True, nogil=True)
def cross(a, b):  # pragma: no cover
    """Cross product of 3-vectors."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@numba.njit(cache=True, nogil=True)
def add(a, b):  # pragma: no cover
    """``a + b`` of 3-vectors."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@numba.njit(cache=True, nogil=True)
def sub(a, b):  # pragma: no cover
    """``a - b`` of 3-vectors."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@numba.njit(cache=True, nogil=True)
def scaled(v, k):  # pragma: no cover
    """``v * k`` of a 3-vector and a number."""
    return (v[0] * k, v[1] * k, v[2] * k)


@numba.njit(cache=True, nogil=True)
def unit(v):  # pragma: no cover
    """``v / |v|`` of a 3-vector."""
    n = norm(v)
    return (v[0] / n, v[1] / n, v[2] / n)

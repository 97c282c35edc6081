"""Elementary functions with the same bits on every CPU (docs/reproducibility.md, issue 26).

Every elementary function a mission computes with (the planner's kernel, the optimizers'
schedules and grids, the flight) comes from here.  What follows is why.

The system's ``libm`` picks its code by CPU: glibc runs an FMA build of ``sin``, ``exp``,
``atan2``... where the CPU has FMA and a plain one where it does not, and other C libraries (macOS,
musl) or other glibc versions have other code again; numpy's float64 ``arccos``, ``sin``,
``exp``... have AVX2 and AVX-512 loops of their own.  Any of them moves the last bit of a result,
and a mission amplifies one bit into another plan.  The functions here use only ``+ - * /`` and
``sqrt`` (which IEEE 754 rounds exactly) and ``floor``/``frexp``/``ldexp`` (exact), evaluated in
a fixed order: numba does not fuse a product and a sum into an FMA (it emits no ``contract``
flag), and plain Python rounds every operation, so a compiled kernel, the pure-Python engine and
any x86-64 or ARM machine compute the same doubles.

Accuracy: within a few units in the last place of the correctly rounded value
(tests/test_fpmath.py compares with ``math`` over wide ranges); the trigonometric reduction is
exact for ``|x| < 2**19 * pi / 2`` and only approximate beyond, where it is still deterministic.
The constants are derived here from decimal expansions of pi and ln 2, not typed in as doubles.
"""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from fractions import Fraction

from numba import njit

_PI_DIGITS = ("3.1415926535897932384626433832795028841971693993751058209749445923078164062862"
              "0899862803482534211706798")
_LN2_DIGITS = ("0.6931471805599453094172321214581765680755001343602552541206800094933936219696"
               "94715605863326996418687542")


def _split(value: Decimal, bits: int) -> tuple[float, float]:
    """``value`` as ``hi + lo``: ``hi`` keeps ``bits`` significant bits (so ``k * hi`` is exact
    for small integers ``k``), ``lo`` the double nearest the rest."""
    m, e = math.frexp(float(value))
    hi = math.ldexp(math.floor(math.ldexp(m, bits) + 0.5), e - bits)
    return hi, float(value - Decimal(hi))


def _atan_decimal(x: Decimal) -> Decimal:
    """arctan(x) for 0 <= x <= 1 to 60 digits (the series after two argument halvings)."""
    with localcontext() as ctx:
        ctx.prec = 70
        for _ in range(2):  # atan x = 2 atan(x / (1 + sqrt(1 + x^2)))
            x = x / (1 + (1 + x * x).sqrt())
        term, total, n, x2 = x, Decimal(0), 0, x * x
        while abs(term) > Decimal(10) ** -65:
            total += term / (2 * n + 1)
            term = -term * x2
            n += 1
        return 4 * total


def _inverse_factorial(n: int) -> float:
    return float(Fraction(1, math.factorial(n)))


_PI = Decimal(_PI_DIGITS)
_LN2 = Decimal(_LN2_DIGITS)
PI_HI, PI_LO = _split(_PI, 53)
PIO2_HI, PIO2_LO = _split(_PI / 2, 53)
TWO_OVER_PI = float(2 / _PI)
# pi/2 in three pieces of 33, 33 and 53 bits: k * P1 and k * P2 are exact for |k| < 2**20
P1, _ = _split(_PI / 2, 33)
P2, _ = _split(_PI / 2 - Decimal(P1), 33)
P3 = float(_PI / 2 - Decimal(P1) - Decimal(P2))
REDUCE_MAX = math.ldexp(1.0, 19) * float(_PI / 2)
LN2_HI, LN2_LO = _split(_LN2, 32)  # e * LN2_HI exact for |e| < 2**21
INV_LN2 = float(1 / _LN2)
EXP_MAX = 709.782712893384  # above: exp overflows
EXP_MIN = -745.1332191019412  # below: exp rounds to 0

# sin r = r + r z (S3 + z (S5 + ...)), cos r = 1 - z/2 + z^2 (C4 + z (C6 + ...)), z = r^2, on
# |r| <= pi/4: the Taylor series, whose next term is below 1e-19 there
S3, S5, S7, S9, S11, S13, S15, S17 = (
    (-1.0 if k % 4 == 3 else 1.0) * _inverse_factorial(k) for k in range(3, 18, 2))
C4, C6, C8, C10, C12, C14, C16, C18 = (
    (1.0 if k % 4 == 0 else -1.0) * _inverse_factorial(k) for k in range(4, 19, 2))
# exp r = 1 + r + r^2/2 + ... + r^13/13! on |r| <= ln2/2 (next term below 4e-18)
E2, E3, E4, E5, E6, E7, E8, E9, E10, E11, E12, E13 = (
    _inverse_factorial(k) for k in range(2, 14))
# log m = f - s (f - 2 R) with s = f / (2 + f), R = z/3 + z^2/5 + ... + z^10/21, z = s^2
L3, L5, L7, L9, L11, L13, L15, L17, L19, L21 = (1.0 / k for k in range(3, 22, 2))
SQRT_HALF = float(Decimal(2).sqrt() / 2)
# atan u = u - u^3/3 + ... - u^19/19 on |u| <= 1/8 (next term below 5e-20), about the
# centres 0, 1/4, 1/2, 3/4, 1
A3, A5, A7, A9, A11, A13, A15, A17, A19 = (
    (-1.0 if k % 4 == 3 else 1.0) / k for k in range(3, 20, 2))
ATAN_QUARTER_HI, ATAN_QUARTER_LO = _split(_atan_decimal(Decimal("0.25")), 53)
ATAN_HALF_HI, ATAN_HALF_LO = _split(_atan_decimal(Decimal("0.5")), 53)
ATAN_3QUARTERS_HI, ATAN_3QUARTERS_LO = _split(_atan_decimal(Decimal("0.75")), 53)
PIO4_HI, PIO4_LO = _split(_PI / 4, 53)


@njit(cache=True)
def _sin_poly(r: float) -> float:
    z = r * r
    p = S15 + z * S17
    p = S13 + z * p
    p = S11 + z * p
    p = S9 + z * p
    p = S7 + z * p
    p = S5 + z * p
    p = S3 + z * p
    return r + r * (z * p)


@njit(cache=True)
def _cos_poly(r: float) -> float:
    z = r * r
    q = C16 + z * C18
    q = C14 + z * q
    q = C12 + z * q
    q = C10 + z * q
    q = C8 + z * q
    q = C6 + z * q
    q = C4 + z * q
    hz = 0.5 * z
    w = 1.0 - hz
    return w + (((1.0 - w) - hz) + (z * z) * q)  # the rounding of 1 - z/2 put back


@njit(cache=True)
def _reduce(x: float) -> tuple[float, int]:
    """``x = k pi/2 + r`` with ``|r| <= pi/4`` (Cody and Waite): r and ``k mod 4``."""
    k = math.floor(x * TWO_OVER_PI + 0.5)
    r = ((x - k * P1) - k * P2) - k * P3
    return r, int(k - 4.0 * math.floor(k * 0.25))


@njit(cache=True)
def sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` with one reduction."""
    if not math.isfinite(x):
        return math.nan, math.nan
    if abs(x) <= 0.7853981633974483:
        return _sin_poly(x), _cos_poly(x)
    r, q = _reduce(x)
    s, c = _sin_poly(r), _cos_poly(r)
    if q == 0:
        return s, c
    if q == 1:
        return c, -s
    if q == 2:
        return -s, -c
    return -c, s


@njit(cache=True)
def sin(x: float) -> float:
    return sincos(x)[0]


@njit(cache=True)
def cos(x: float) -> float:
    return sincos(x)[1]


@njit(cache=True)
def tan(x: float) -> float:
    s, c = sincos(x)
    return s / c


@njit(cache=True)
def _atan_poly(u: float) -> float:
    z = u * u
    p = A17 + z * A19
    p = A15 + z * p
    p = A13 + z * p
    p = A11 + z * p
    p = A9 + z * p
    p = A7 + z * p
    p = A5 + z * p
    p = A3 + z * p
    return u + u * (z * p)


@njit(cache=True)
def _atan_unit(t: float) -> float:
    """arctan t for 0 <= t <= 1: about the nearest centre c, atan c + atan((t - c)/(1 + t c))."""
    if t < 0.125:
        return _atan_poly(t)
    if t < 0.375:
        return ATAN_QUARTER_HI + (ATAN_QUARTER_LO + _atan_poly((t - 0.25) / (1.0 + 0.25 * t)))
    if t < 0.625:
        return ATAN_HALF_HI + (ATAN_HALF_LO + _atan_poly((t - 0.5) / (1.0 + 0.5 * t)))
    if t < 0.875:
        return ATAN_3QUARTERS_HI + (ATAN_3QUARTERS_LO
                                    + _atan_poly((t - 0.75) / (1.0 + 0.75 * t)))
    return PIO4_HI + (PIO4_LO + _atan_poly((t - 1.0) / (1.0 + t)))


@njit(cache=True)
def atan(x: float) -> float:
    if math.isnan(x):
        return x
    t = abs(x)
    a = _atan_unit(t) if t <= 1.0 else PIO2_HI - (_atan_unit(1.0 / t) - PIO2_LO)
    return math.copysign(a, x)


@njit(cache=True)
def atan2(y: float, x: float) -> float:
    """The angle of (x, y) in [-pi, pi], with C's signed zeros and infinities."""
    if math.isnan(x) or math.isnan(y):
        return x + y
    ax, ay = abs(x), abs(y)
    if ay == 0.0:
        a = 0.0 if math.copysign(1.0, x) > 0.0 else PI_HI
    elif ax == 0.0:
        a = PIO2_HI
    elif math.isinf(ax) or math.isinf(ay):
        if math.isinf(ax) and math.isinf(ay):
            a = 0.25 * PI_HI if x > 0.0 else 0.75 * PI_HI
        elif math.isinf(ay):
            a = PIO2_HI
        else:
            a = 0.0 if x > 0.0 else PI_HI
    else:
        if ay <= ax:
            a = _atan_unit(ay / ax)
        else:
            a = PIO2_HI - (_atan_unit(ax / ay) - PIO2_LO)
        if x < 0.0:
            a = PI_HI - (a - PI_LO)
    return math.copysign(a, y)


@njit(cache=True)
def asin(x: float) -> float:
    if not abs(x) <= 1.0:
        return math.nan
    return atan2(x, math.sqrt((1.0 - x) * (1.0 + x)))


@njit(cache=True)
def acos(x: float) -> float:
    if not abs(x) <= 1.0:
        return math.nan
    return atan2(math.sqrt((1.0 - x) * (1.0 + x)), x)


@njit(cache=True)
def exp(x: float) -> float:
    if math.isnan(x):
        return x
    if x > EXP_MAX:
        return math.inf
    if x < EXP_MIN:
        return 0.0
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    p = E12 + r * E13
    p = E11 + r * p
    p = E10 + r * p
    p = E9 + r * p
    p = E8 + r * p
    p = E7 + r * p
    p = E6 + r * p
    p = E5 + r * p
    p = E4 + r * p
    p = E3 + r * p
    p = E2 + r * p
    return math.ldexp(1.0 + (r + (r * r) * p), int(k))


@njit(cache=True)
def log(x: float) -> float:
    if not x > 0.0:
        return -math.inf if x == 0.0 else math.nan
    if math.isinf(x):
        return x
    m, e = math.frexp(x)  # x = m 2^e, 0.5 <= m < 1
    if m < SQRT_HALF:
        m *= 2.0
        e -= 1
    f = m - 1.0  # exact
    s = f / (2.0 + f)
    z = s * s
    p = L19 + z * L21
    p = L17 + z * p
    p = L15 + z * p
    p = L13 + z * p
    p = L11 + z * p
    p = L9 + z * p
    p = L7 + z * p
    p = L5 + z * p
    p = L3 + z * p
    log_m = f - s * (f - 2.0 * (z * p))
    return (e * LN2_LO + log_m) + e * LN2_HI


@njit(cache=True)
def pow(x: float, y: float) -> float:
    """``x ** y`` as ``exp(y log x)`` (the relative error grows with ``|y log x|``: a few ulp
    for the exponents the optimizers use); integer powers of a negative base keep their sign."""
    if y == 0.0 or x == 1.0:
        return 1.0
    if math.isnan(x) or math.isnan(y):
        return x + y
    if x == 0.0:
        return 0.0 if y > 0.0 else math.inf
    if x < 0.0:
        if y != math.floor(y):
            return math.nan
        mag = exp(y * log(-x))
        return -mag if math.floor(y * 0.5) * 2.0 != y else mag
    return exp(y * log(x))


# Inline twins of sincos and atan2: the same source, compiled into each caller (numba's
# ``inline="always"``) instead of called.  The flight's step loop calls sincos six times and
# atan2 twice a step; an out-of-line call there costs the call and the spill and reload of
# every live floating-point value around it (x86-64 preserves no vector register across a
# call).  Same operations in the same order: the same results.
# Under NUMBA_DISABLE_JIT (the plain-Python engine the tests compare with) njit returns the
# function itself, which has no ``py_func``.
sincos_inline = njit(cache=True, inline="always")(getattr(sincos, "py_func", sincos))
atan2_inline = njit(cache=True, inline="always")(getattr(atan2, "py_func", atan2))

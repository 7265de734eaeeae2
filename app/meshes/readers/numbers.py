"""Decimal numbers parsed from token spans of a byte buffer, vectorised over the tokens.

Each function takes a uint8 buffer and the [start, end) spans of its tokens. Mesh files print
their numbers in a few fixed layouts ("-0.123456", "12.5", "1.5e-03"), so tokens are grouped
by layout (length, sign, where the point and the exponent are) and each group is read column
by column: one NumPy pass per character position of a group, never one Python step per
number. Tokens in rare layouts take a general column-walking pass.

A float is exactly what Python's float() (strtod) gives: the mantissa is read as an exact
integer and, where it is at most 2**53 and the decimal exponent at most 22 in magnitude, one
IEEE multiplication or division by the exactly represented power of ten rounds it correctly
(Clinger's fast path). Other tokens (17-digit mantissas, large exponents, nan, inf) go
through float() one by one: they are rare in mesh files.
"""

from __future__ import annotations

import numpy as np

MAX_MANTISSA_DIGITS = 18  # 10**18 < 2**63: the digits accumulate in an int64 without overflow
_TABLE_WIDTH = 24  # three 64-bit words: Python's 17-digit repr with sign and exponent fits
MAX_FIXED_LENGTH = _TABLE_WIDTH  # longer tokens take the general pass
_EXACT_MANTISSA = 2 ** 53
_EXACT_POWER = 22  # 10**22 is the largest power of ten a float64 holds exactly
_POWERS = 10.0 ** np.arange(_EXACT_POWER + 1)
_EXTENDED_POWER = 27  # 10**27 = 2**27 * 5**27 and 5**27 < 2**64: exact in the x87 format
_EXTENDED = np.finfo(np.longdouble).nmant >= 63  # x86's 80-bit long double (or wider)
_LONG_POWERS = np.cumprod(np.concatenate([[1], np.full(_EXTENDED_POWER, 10)]).astype(
    np.longdouble))  # by multiplication in long double: each power exact
_DIGIT0 = np.uint8(ord("0"))
_DOT, _PLUS, _MINUS, _SLASH, _E = (ord(c) for c in ".+-/e")
_BYTE_MASKS = np.array([(1 << (8 * k)) - 1 for k in range(9)], dtype=np.uint64)
_ZERO8 = np.zeros(1, dtype=np.int8)  # keeps a concatenation with an int8 mask int8
_INT_DIGITS = 15  # integers (indices, counts) of up to 15 digits: exact in float64
_LAYOUT_GROUPS = 24  # the most common layouts read as fixed groups
_MIN_GROUP = 32  # a layout with fewer tokens joins the general pass


def parse_floats(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray):
    """(values float64, ok bool) for the tokens buf[starts[i]:ends[i]]; ok is False where a
    token is not a decimal number."""
    starts = np.asarray(starts, dtype=np.int64)
    lengths = np.asarray(ends, dtype=np.int64) - starts
    count = len(starts)
    values = np.full(count, np.nan)
    ok = np.zeros(count, dtype=bool)
    short = np.flatnonzero((lengths > 0) & (lengths <= MAX_FIXED_LENGTH))
    if len(short):
        table, key = _layouts(buf, starts[short], lengths[short])
        done = np.zeros(len(short), dtype=bool)
        for rows, layout in _layout_groups(key):
            values[short[rows]], ok[short[rows]] = _fixed_layout(table[rows], layout)
            done[rows] = True
        short = short[~done]
    rest = np.union1d(short, np.flatnonzero((lengths <= 0) | (lengths > MAX_FIXED_LENGTH)))
    if len(rest):
        values[rest], ok[rest] = _general(buf, starts[rest], lengths[rest])
    return _with_fallback(buf, starts, lengths, values, ok)


def parse_ints(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray):
    """(values int64, ok bool) for optionally signed decimal integers of up to 15 digits.

    Each token is read right-aligned: the window of bytes that ends where it ends puts its
    last digit in the last column, so column j weighs 10**(width-1-j) for every token, and
    one dot product of the masked digit table gives all the values (exactly: integers below
    2**53 in float64)."""
    starts = np.asarray(starts, dtype=np.int64)
    ends = np.asarray(ends, dtype=np.int64)
    lengths = ends - starts
    count = len(starts)
    if count == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)
    first = buf[starts]
    negative = first == _MINUS
    signed = negative | (first == _PLUS)
    digits_count = lengths - signed
    width = int(min(lengths.max(), _INT_DIGITS + 1))
    padded = np.concatenate([np.zeros(width, dtype=np.uint8), buf])
    table = np.lib.stride_tricks.sliding_window_view(padded, width)[ends]  # ends at `end`
    in_number = np.arange(width) >= (width - np.minimum(digits_count, width))[:, None]
    digits = np.where(in_number, table - _DIGIT0, 0)
    ok = (digits_count > 0) & (digits_count <= _INT_DIGITS)
    not_digit = digits > 9
    if not_digit.any():  # only then the slower row by row test
        ok &= ~not_digit.any(axis=1)
    # float32 holds every integer below 2**24 exactly: indices of up to 7 digits
    real = np.float32 if width <= 7 else np.float64
    weights = (10.0 ** np.arange(width - 1, -1, -1)).astype(real)
    magnitude = (digits.astype(real) @ weights).astype(np.int64)
    return np.where(negative, -magnitude, magnitude), ok


def split_fields(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray, separator: int):
    """Sub-tokens of each token between `separator` bytes ("12/5/7" -> "12", "5", "7"):
    (sub starts, sub ends, owning token, field number within its token). Empty fields
    ("1//7") give no sub-token: their field number is skipped."""
    starts = np.asarray(starts, dtype=np.int64)
    ends = np.asarray(ends, dtype=np.int64)
    if len(starts) == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty, empty
    low, high = int(starts[0]), int(ends[-1])
    region = buf[low:high]
    inside = np.zeros(high - low + 2, dtype=np.int8)  # +1 from a token's start to its end
    inside[starts - low + 1] = 1  # tokens are apart: no start is another token's end
    inside[ends - low + 1] = -1
    in_token = np.cumsum(inside[1:-1], dtype=np.int8).view(bool)
    is_separator = region == separator
    solid = in_token & ~is_separator
    edges = np.diff(np.concatenate((_ZERO8, solid.view(np.int8), _ZERO8)))
    sub_starts = np.flatnonzero(edges == 1) + low
    sub_ends = np.flatnonzero(edges == -1) + low
    owner = np.searchsorted(starts, sub_starts, side="right") - 1
    separators_before = np.concatenate((np.zeros(1, np.int32),
                                        np.cumsum(is_separator & in_token, dtype=np.int32)))
    field = separators_before[sub_starts - low] - separators_before[starts[owner] - low]
    return sub_starts, sub_ends, owner, field


def separator_counts(buf: np.ndarray, starts: np.ndarray, ends: np.ndarray, separator: int):
    """How many `separator` bytes each token holds."""
    _, counts = _first_offset(buf == separator, np.asarray(starts, np.int64),
                              np.asarray(ends, np.int64) - np.asarray(starts, np.int64))
    return counts


# --- the passes ------------------------------------------------------------------------------

def _first_offset(mask: np.ndarray, starts: np.ndarray, lengths: np.ndarray):
    """Per token: the offset of the first byte where `mask` holds (-1 if none), and the count."""
    count = len(starts)
    positions = np.flatnonzero(mask)
    owner = np.searchsorted(starts, positions, side="right") - 1
    inside = owner >= 0
    inside[inside] &= positions[inside] < starts[owner[inside]] + lengths[owner[inside]]
    positions, owner = positions[inside], owner[inside]
    counts = np.bincount(owner, minlength=count)
    first = np.full(count, -1, dtype=np.int64)
    leading = np.ones(len(owner), dtype=bool)  # owners ascend: the first of each run
    leading[1:] = owner[1:] != owner[:-1]
    first[owner[leading]] = positions[leading] - starts[owner[leading]]
    return first, counts


def _sign(buf: np.ndarray, starts: np.ndarray):
    first = buf[starts]
    negative = first == _MINUS
    return negative, (negative | (first == _PLUS)).astype(np.int64)


def _layouts(buf: np.ndarray, starts: np.ndarray, lengths: np.ndarray):
    """Each token's bytes as a row of a (n, 24) table (zero past its end), and its layout key:
    length, sign, offsets of the point and of the exponent mark, exponent sign (-1: a token
    with two points or two exponent marks). The table is read as three 64-bit words per row
    so that finding the point and the 'e' costs a few word operations per token."""
    padded = np.concatenate([buf, np.zeros(_TABLE_WIDTH, dtype=np.uint8)])
    table = np.lib.stride_tricks.sliding_window_view(padded, _TABLE_WIDTH)[starts]
    words = table.view("<u8")
    for word in range(_TABLE_WIDTH // 8):  # zero the bytes past each token's end
        words[:, word] &= _BYTE_MASKS[np.clip(lengths - 8 * word, 0, 8)]
    dot, dots = _first_byte(words, _repeat_byte(_DOT), 0)
    e, es = _first_byte(words, _repeat_byte(_E), _repeat_byte(32))
    first = table[:, 0]
    signed = (first == _MINUS) | (first == _PLUS)
    after_e = table[np.arange(len(table)), np.clip(e + 1, 0, _TABLE_WIDTH - 1)]
    exponent_signed = (e >= 0) & ((after_e == _MINUS) | (after_e == _PLUS))
    key = lengths | (signed.astype(np.int64) << 5) | ((dot + 1) << 6) | ((e + 1) << 11) \
        | (exponent_signed.astype(np.int64) << 16)
    return table, np.where((dots <= 1) & (es <= 1), key, -1)


def _repeat_byte(value: int) -> np.uint64:
    return np.uint64(value * 0x0101010101010101)


def _first_byte(words: np.ndarray, pattern: np.uint64, fold: np.uint64):
    """Per row of words: the first byte offset equal to `pattern`'s byte after OR-ing
    `fold` (-1 if none), and how many bytes are."""
    low7 = np.uint64(0x7F7F7F7F7F7F7F7F)
    first = np.full(len(words), -1, dtype=np.int64)
    count = np.zeros(len(words), dtype=np.int64)
    for half in range(words.shape[1] - 1, -1, -1):  # the low word last: its match wins
        x = (words[:, half] | fold) ^ pattern
        zero = ~(((x & low7) + low7) | x | low7)  # 0x80 in each byte of x that is zero
        count += np.bitwise_count(zero)
        lowest = zero & (~zero + np.uint64(1))
        bit = np.frexp(lowest.astype(np.float64))[1] - 1
        first = np.where(zero != 0, half * 8 + bit // 8, first)
    return first, count


def _layout_groups(key: np.ndarray, min_group: int = _MIN_GROUP, groups: int = _LAYOUT_GROUPS):
    """(member rows, layout key) of the most common layouts (key -1: none)."""
    valid = key >= 0
    if not valid.any():
        return []
    counts = np.bincount(key[valid])
    common = np.flatnonzero(counts >= min_group)
    common = common[np.argsort(counts[common])[::-1][:groups]]
    return [(np.flatnonzero(key == layout), int(layout)) for layout in common]


def _fixed_layout(table: np.ndarray, layout: int):
    """Rows of tokens that share one layout -> (values, ok); NaN where the fast path does not
    apply exactly (float() decides those)."""
    length, sign = layout & 31, (layout >> 5) & 1
    dot_at, e_at = ((layout >> 6) & 31) - 1, ((layout >> 11) & 31) - 1
    exp_sign = (layout >> 16) & 1
    count = len(table)
    mantissa_end = e_at if e_at >= 0 else length
    mantissa_columns = [c for c in range(sign, mantissa_end) if c != dot_at]
    exponent_columns = list(range(e_at + 1 + exp_sign, length)) if e_at >= 0 else []
    if not mantissa_columns or (e_at >= 0 and not exponent_columns) \
            or len(mantissa_columns) > MAX_MANTISSA_DIGITS or len(exponent_columns) > 6:
        return np.full(count, np.nan), np.zeros(count, dtype=bool)
    mantissa, good = _digit_value(table[:, mantissa_columns])
    if exponent_columns:
        exponent, exponent_good = _digit_value(table[:, exponent_columns])
        exponent = exponent.astype(np.int64)
        good &= exponent_good
        if exp_sign:
            exponent = np.where(table[:, e_at + 1] == _MINUS, -exponent, exponent)
    else:
        exponent = 0
    fraction = (mantissa_end - dot_at - 1) if dot_at >= 0 else 0
    negative = table[:, 0] == _MINUS if sign else np.zeros(count, dtype=bool)
    return _scaled(mantissa, exponent - fraction, negative), good


def _digit_value(columns: np.ndarray, exact_int: bool = False):
    """The integer each row of digit characters spells, and whether every character is a
    digit. Up to 15 digits one float64 dot product is exact (every product and partial sum is
    an integer below 2**53); longer rows accumulate in int64 (up to 18 digits)."""
    digits = columns - _DIGIT0
    good = (digits <= 9).all(axis=1)
    width = columns.shape[1]
    if width <= 15:
        value = digits.astype(np.float64) @ (10.0 ** np.arange(width - 1, -1, -1))
        return (value.astype(np.int64) if exact_int else value), good
    value = np.zeros(len(columns), dtype=np.int64)
    for column in range(width):
        value = value * 10 + digits[:, column]
    return value, good


def _general(buf, starts, lengths):
    """Any layout, one column at a time with a small state machine per token."""
    count = len(starts)
    negative, signed = _sign(buf, np.minimum(starts, len(buf) - 1))
    cursor = starts + signed
    remaining = lengths - signed
    mantissa = np.zeros(count, dtype=np.int64)
    digits = np.zeros(count, dtype=np.int16)  # mantissa digits read (leading zeros included)
    fraction = np.zeros(count, dtype=np.int16)  # of them, after the point
    exponent = np.zeros(count, dtype=np.int64)
    exponent_digits = np.zeros(count, dtype=np.int16)
    exponent_negative = np.zeros(count, dtype=bool)
    # phase: 0 integer part, 1 after the point, 2 just after 'e' (a sign may come), 3 exponent
    phase = np.zeros(count, dtype=np.int8)
    bad = remaining <= 0
    last = len(buf) - 1
    for column in range(int(remaining.max(initial=0))):
        active = column < remaining
        c = buf[np.minimum(cursor + column, last)]
        digit = c - _DIGIT0  # wraps for bytes below '0'
        is_digit = active & (digit <= 9)
        in_mantissa = is_digit & (phase < 2)
        mantissa = np.where(in_mantissa & (digits < MAX_MANTISSA_DIGITS), mantissa * 10 + digit,
                            mantissa)
        digits += in_mantissa
        fraction += in_mantissa & (phase == 1)
        in_exponent = is_digit & (phase >= 2)
        exponent = np.where(in_exponent & (exponent_digits < 6), exponent * 10 + digit, exponent)
        exponent_digits += in_exponent
        is_dot = active & (c == _DOT)
        is_e = active & ((c | 32) == _E)
        is_sign = active & ((c == _PLUS) | (c == _MINUS))
        exponent_negative |= is_sign & (c == _MINUS) & (phase == 2)
        bad |= (active & ~(is_digit | is_dot | is_e | is_sign)) | (is_dot & (phase != 0)) \
            | (is_e & (phase >= 2)) | (is_sign & (phase != 2))
        phase = np.where(is_dot, 1, phase)
        phase = np.where(is_e, 2, phase)
        phase = np.where(in_exponent | (is_sign & (phase == 2)), 3, phase)
    # overlong numbers were not accumulated in full: float() reads them
    bad |= (digits == 0) | ((phase >= 2) & (exponent_digits == 0)) \
        | (digits > MAX_MANTISSA_DIGITS) | (exponent_digits > 6)
    power = np.where(exponent_negative, -exponent, exponent) - fraction
    return _scaled(mantissa, power, negative), ~bad


def _scaled(mantissa: np.ndarray, power, negative: np.ndarray) -> np.ndarray:
    """mantissa * 10**power (an exact integer mantissa up to 10**18), correctly rounded, or
    NaN where neither pass below can promise that (float() decides those).

    Fast path: mantissa <= 2**53 and |power| <= 22, one correctly rounded IEEE operation.
    Longer mantissas (the 17 digits of Python's repr, numpy-stl, trimesh) and powers up to
    27: one operation in the x87 80-bit format, where both operands are exact and the result
    is within 2**-64 of the true value; rounding that to float64 is correct unless the
    result lies within that error of a halfway point between two float64s, which is checked
    (those few go to float())."""
    mantissa = np.asarray(mantissa)
    power = np.broadcast_to(np.asarray(power, dtype=np.int64), mantissa.shape)
    fast = (mantissa >= 0) & (mantissa <= _EXACT_MANTISSA) & (np.abs(power) <= _EXACT_POWER)
    scale = _POWERS[np.minimum(np.abs(power), _EXACT_POWER)]
    exact_mantissa = np.where(fast, mantissa, 0).astype(np.float64)
    magnitude = np.where(fast, np.where(power >= 0, exact_mantissa * scale,
                                        exact_mantissa / scale), np.nan)
    extended = ~fast & (mantissa >= 0) & (np.abs(power) <= _EXTENDED_POWER)
    if _EXTENDED and extended.any():
        magnitude[extended] = _extended_scaled(mantissa[extended], power[extended])
    return np.where(negative, -magnitude, magnitude)


def _extended_scaled(mantissa: np.ndarray, power: np.ndarray) -> np.ndarray:
    wide = mantissa.astype(np.longdouble)  # exact: at most 10**18 < 2**63
    scale = _LONG_POWERS[np.abs(power)]
    result = np.where(power >= 0, wide * scale, wide / scale)
    rounded = result.astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        ulp = np.spacing(rounded).astype(np.longdouble)
        offset = np.abs((result - rounded.astype(np.longdouble)) / ulp)
    halfway = np.abs(offset - 0.5) < 2.0 ** -8  # the 80-bit result's error is ~2**-12 ulp
    return np.where(halfway | ~np.isfinite(rounded) | (rounded == 0) & (mantissa != 0),
                    np.nan, rounded)


def _with_fallback(buf, starts, lengths, values, ok):
    """float() for the tokens the vectorised passes could not read exactly."""
    ok &= ~np.isnan(values)
    for i in np.flatnonzero(~ok):  # rare: long mantissas, big exponents, nan, inf, garbage
        token = buf[starts[i]:starts[i] + lengths[i]].tobytes()
        if b"_" in token or not token:  # float() also reads "1_0" and spaces
            continue
        try:
            values[i], ok[i] = float(token), True
        except ValueError:
            pass
    return values, ok

"""Numbers, counts and durations as a person writes them, for every text cptlogs prints.

``number(0.666667)`` is ``0.67``, ``number(10.0)`` is ``10``; ``count(1, "gap")`` is
``1 gap``, ``count(2736, "row")`` ``2,736 rows``; ``duration(11520)`` is ``3 h 12 min``
and ``duration(275831630.7)`` is ``8.7 years``, never a bare count of seconds.
``docs/ingest.md`` lists the rules.
"""

import math

SECONDS_PER_YEAR = 365.2425 * 86400
"""The mean Gregorian year, s: the unit of durations of a year or more."""
_STEPS = ((86400, "d", 3600, "h"), (3600, "h", 60, "min"), (60, "min", 1, "s"))
"""Durations below a day, an hour... : (unit s, name, next smaller unit s, its name)."""


def number(value: float, significant: int = 2) -> str:
    """``value`` rounded to ``significant`` digits (never fewer than its whole digits),
    trailing zeros dropped: ``10``, ``0.67``, ``1.5``, ``1234``, ``-0.05``.

    NaN and infinities print as ``nan``, ``inf`` and ``-inf``.
    """
    value = float(value)
    if not math.isfinite(value):
        return str(value)
    if value == 0:
        return "0"
    magnitude = math.floor(math.log10(abs(value)))
    decimals = max(0, significant - 1 - magnitude)
    text = f"{value:.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text == "-0" else text


MISSING = "n/a"
"""A statistic that is not there (NaN: no valid run, too few for a spread...)."""


def measured(value: float, spec: str, unit: str = "") -> str:
    """A statistic in the format ``spec``, then its ``unit`` (after a space) if any:
    ``measured(1.234, ".2f", "m")`` is ``1.23 m``; NaN is :data:`MISSING`, without the unit."""
    if math.isnan(value):
        return MISSING
    return f"{value:{spec}} {unit}" if unit else f"{value:{spec}}"


def latlon(lat: float, lon: float) -> str:
    """A position in degrees with its hemispheres, five decimals (about a metre):
    ``36.18330 N 75.74976 W``."""
    return f"{abs(lat):.5f} {'N' if lat >= 0 else 'S'} {abs(lon):.5f} {'E' if lon >= 0 else 'W'}"


def noun(n: int, word: str, plural: str | None = None) -> str:
    """``word`` as ``n`` of it needs: itself for 1, else ``plural`` (default ``word + "s"``)."""
    return word if n == 1 else plural or word + "s"


def whole(n: int) -> str:
    """A whole number with thousands separators: ``7``, ``2,736``, ``-1,000,000``."""
    return f"{int(n):,}"


def count(n: int, word: str, plural: str | None = None) -> str:
    """``n`` and ``word`` in the number it needs: ``1 gap``, ``0 gaps``, ``2,736 rows``."""
    return f"{whole(n)} {noun(n, word, plural)}"


def duration(seconds: float) -> str:
    """A duration in the two largest units that matter: ``12.3 s``, ``3 min 32 s``,
    ``3 h 12 min``, ``2 d 5 h``; a year or more in years: ``8.7 years``.

    Each form is rounded to its smaller unit (``3 h 12 min`` is to the minute);
    a negative duration gets a minus sign, NaN prints as ``unknown``.
    """
    seconds = float(seconds)
    if math.isnan(seconds):
        return "unknown"
    if seconds < 0:
        return f"-{duration(-seconds)}"
    if math.isinf(seconds):
        return "forever"
    if seconds >= SECONDS_PER_YEAR:
        years = number(seconds / SECONDS_PER_YEAR)
        return f"{years} year{'' if years == '1' else 's'}"
    for unit_s, name, small_s, small_name in _STEPS:
        whole = round(seconds / small_s)
        if whole * small_s >= unit_s:
            big, rest = divmod(whole, unit_s // small_s)
            return f"{big} {name}" + (f" {rest} {small_name}" if rest else "")
    return f"{number(seconds, 3)} s"


def rate_hz(hz: float | None) -> str:
    """A sample rate: ``10 Hz``, ``0.67 Hz``; ``-`` when unknown (None or 0)."""
    return f"{number(hz)} Hz" if hz else "-"


def offset_s(seconds: float) -> str:
    """A clock offset with its sign, to the digit it was given: ``+275831415.36 s``."""
    return f"{'+' if seconds > 0 else ''}{number(seconds, 15)} s"

"""Units read off names: the project's convention is that a key ends in its unit
(``force_N``, ``stiffness_N_per_m``, ``rate_hz``), so tables, the schema reference and the
docs say a value's unit without a table of their own."""

from __future__ import annotations

#: A key's unit, read off its suffix (the project's naming convention), longest first.
UNITS = (
    ("_m2_per_s3", "m²/s³"),
    ("_m_per_s2", "m/s²"),
    ("_Ns_per_m", "N·s/m"),
    ("_N_per_m", "N/m"),
    ("_N_per_s", "N/s"),
    ("_m_per_s", "m/s"),
    ("_rad_s", "rad/s"),
    ("_per_s", "1/s"),
    ("_m_s", "m/s"),
    ("_mm_s", "mm/s"),
    ("_deg", "°"),
    ("_rad", "rad"),
    ("_kg", "kg"),
    ("_Hz", "Hz"),
    ("_hz", "Hz"),
    ("_ms", "ms"),
    ("_mm", "mm"),
    ("_N", "N"),
    ("_s", "s"),
    ("_m", "m"),
)


def unit_of(key: str) -> str:
    """The unit a key's suffix names ("" for none)."""
    return split_unit(key)[1]


def split_unit(key: str) -> tuple[str, str]:
    """(the key without its unit suffix, the unit)."""
    for suffix, unit in UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            return key[: -len(suffix)], unit
    return key, ""

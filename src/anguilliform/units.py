"""Unit conversion at the boundary (style.md §5): the source's mm, mN/mm², cm to SI."""

MM = 1e-3  #: m per mm
CM = 1e-2  #: m per cm
MN_PER_MM2 = 1e3  #: Pa per mN/mm² (1 mN/mm² = 1 kPa)
STRESS_UNIT = MN_PER_MM2  #: the unit of P in (S 37), spec §7
WIDTH_UNIT = CM  #: the unit of b in (S 37), spec §7

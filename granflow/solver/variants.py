"""The names of the solver's constitutive variants (no numerics, so that the command line can
offer them without importing numpy); :mod:`.model` builds the law of each."""

#: Granular variants (Section 3.2): whether each keeps mu2 and mu3.  Figs. 11-14 and S1 compare
#: all four, and ``granflow solve --missing`` solves each of them at every catalog angle.
GRANULAR_VARIANTS = {
    "second_order": (True, True),
    "mu2_zero": (False, True),
    "mu3_zero": (True, False),
    "first_order": (False, False),
}
#: Every variant: the granular ones and the two verification laws.
VARIANTS = (*GRANULAR_VARIANTS, "newtonian", "second_order_fluid")

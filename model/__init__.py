"""The symbolic model: one CasADi definition per equation of the paper (see README, Layout)."""

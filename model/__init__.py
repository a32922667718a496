"""The symbolic model: one CasADi definition per equation of the paper (README, "Architecture"; docs/model.md)."""

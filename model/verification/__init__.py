"""The verification of the model against the paper: derivations, Hurwitz and theorem
conditions, the law's structure and the Lyapunov terms on the closed loop.

It imports the model (``auvswarm.model.*``); nothing in the model imports it. The
modules are layered, each importing only those above it: ``common`` (the Check record,
sampling) → ``layout`` (the vehicle's rows) → ``flows``, ``eso_matrices`` →
``derivation_*`` → ``derivations`` → ``conditions`` → ``structure`` →
``lyapunov_terms`` → ``lyapunov_bounds`` → ``latex`` → ``lyapunov_forms``.
"""

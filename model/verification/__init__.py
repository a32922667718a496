"""The verification of the model against the paper: derivations, Hurwitz and theorem
conditions, the law's structure and the Lyapunov terms on the closed loop.

It imports the model (``auvswarm.model.*``); nothing in the model imports it. The
modules are layered, each importing only modules before it in this list:

- ``common``: the :class:`~.common.Check` record, sampled residuals, parameters by name;
- ``layout``: the vehicle's rows, channels and parameter names, in one place;
- ``flows``: sampling ranges, the leader's and the plant's exact flows;
- ``eso_matrices``: ESO error dynamics (Eqs. (48), (51), (52)), L and Q of Eq. (49);
- ``derivation_frames``, ``derivation_guidance``, ``derivation_observer``,
  ``derivation_plant``, ``derivation_eso``, and ``derivations`` that lists them;
- ``conditions``: Hurwitz checks and the conditions of Theorems 1, 3 and 4;
- ``structure``: the law is velocity-free, distributed and relative (Jacobian sparsity);
- ``lyapunov_terms``, ``lyapunov_bounds``: the terms of Theorems 1-4 on the closed loop
  and their claimed bounds along a trajectory;
- ``latex``, ``lyapunov_forms``: the terms in error coordinates, printed.

tests/test_verification_layers.py checks this (no cycle, imports at top level only).
"""

"""Every derivation check (kind ``derivation``), in the order of the paper.

Each equation the paper derives from others is recomputed with CasADi from the model's
own functions and compared with them. Identities are evaluated on seeded random samples
(CasADi cannot simplify trigonometric identities) and the worst absolute residual is
reported. Where the printed equation differs from the derivation, the printed form is
typed in (in the ``derivation_*`` modules, and only there) and its residual reported
beside the implemented one: status ``differs_from_print``.
"""
from __future__ import annotations

import numpy as np

from auvswarm.model.verification.common import Check
from auvswarm.model.verification.derivation_eso import (check_eso_error, check_eso_model,
    check_table1_Kp3)
from auvswarm.model.verification.derivation_frames import (check_eq4, check_eq5, check_eq7_8,
    check_eq16_17)
from auvswarm.model.verification.derivation_guidance import (check_eq22_67, check_eq24_25,
    check_eq26_Delta, check_eq69)
from auvswarm.model.verification.derivation_observer import check_eq37_I6, check_eq38
from auvswarm.model.verification.derivation_plant import check_eq1_Dw, check_eq36
from auvswarm.model.verification.eso_matrices import ESOS


def derivation_checks(prm: np.ndarray, lp: np.ndarray) -> list[Check]:
    """Every derivation check, in the order of the paper."""
    out = [check_eq1_Dw(prm), check_eq4(), check_eq5(lp), *check_eq7_8(lp),
           check_eq16_17(lp, prm)]
    out += [check_eso_model(w, prm, lp) for w in ESOS]
    out += [check_eq22_67(prm), check_eq24_25(), check_eq26_Delta(prm), check_eq69(),
            check_eq36(prm),
            check_eq37_I6(prm), check_eq38(prm)]
    out += [check_eso_error(w, prm, lp) for w in ESOS]
    out.append(check_table1_Kp3(prm, lp))
    return out

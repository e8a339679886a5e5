"""Vector force balance on the contact network: beyond the scalar model.

The scalar model (MODEL.md) neglects "the vectorial nature of the forces";
this stage puts it back on the same geometry, walls, floor and periodic boxes:

- :func:`solve`: one static force network balancing every grain (normal
  forces f_n ≥ 0, tangential forces within Coulomb's cone |f_t| ≤ μ f_n,
  force and torque balance per grain), frictionless by a sparse LU when the
  network is isostatic, otherwise the least-norm network by a conic solver;
- :func:`ensemble`: the force-network ensemble (Snoeijer, Vlugt, van Hecke &
  van Saarloos, PRL 92, 054302, 2004), uniform samples of all admissible
  networks by hit-and-run, with chain diagnostics;
- :func:`residual`: the per-grain force and torque imbalance of any network
  (solved, sampled or imported from a DEM).
"""

from ._ensemble import ForceEnsemble, ensemble
from ._residual import residual
from ._solve import ForceBalanceError, solve

__all__ = ["solve", "ensemble", "residual", "ForceEnsemble", "ForceBalanceError"]

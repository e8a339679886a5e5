"""Vector force balance on the contact network: beyond the scalar model.

The scalar model (docs/model.md) neglects "the vectorial nature of the forces";
this stage puts it back on the same geometry, walls, floor and periodic boxes:

- :func:`solve`: one static force network balancing every grain (normal
  forces f_n ≥ 0, tangential forces within Coulomb's cone |f_t| ≤ μ f_n,
  force and torque balance per grain), frictionless by a sparse LU when the
  network is isostatic, otherwise the least-norm network by a conic solver;
- :func:`ensemble`: the force-network ensemble (Snoeijer, Vlugt, van Hecke &
  van Saarloos, PRL 92, 054302, 2004), uniform samples of all admissible
  networks by a billiard walk (hit-and-run for 3D cones) on several chains,
  with their diagnostics (effective sample size, R-hat);
- :func:`residual`: the per-grain force and torque imbalance of any network
  (solved, sampled or imported from a DEM).

Solver choice (measured by ``benchmarks/forces.py``): Clarabel's interior
point handles the 3D Coulomb cones exactly as second-order cones, and the
least-norm objective makes the returned network unique (an LP vertex is not).
On a 10⁴-grain 2D deposition (μ = 1, 4·10⁴ unknowns) it took 97 s, 15 times
one sparse direct solve of the same equations (which ignores the cones and
left 1115 contacts in tension and 6957 outside the cone), peak RSS 0.40 GB,
on a 2-core machine at load 15; the ratio is about the number of
interior-point iterations, each one sparse factorisation (assembly is
vectorised and takes well under a second). The 2D KKT systems are now
factorised by qdldl (the whole solve of that deposition: 4.1 CPU seconds
against 7.4 with faer), the 3D ones by faer (7-16 times faster than qdldl
there). In CPU time (summed over threads)
the 2D ratio is 8.3 s / 0.49 s = 17; on the quiet machine 9.3 s against
0.39 s (24). A 3000-grain 3D deposition (μ = 1, 2.6·10⁴ unknowns), quiet:
25.7 s against 6.2 s (4.2). A 10⁴-grain 3D deposition (μ = 1,
8.8·10⁴ unknowns) took 48 min at load 10-15 (residual 1.9e-11, peak RSS
3.3 GB). A 2000-grain 3D deposition
takes 15 iterations at μ = 1 but 36 at μ = 0.5, where a few of its grains
are at the edge of feasibility; an infeasible network costs a second, larger
conic program to name its grains. HiGHS (``method="lp"``, minimum total
normal force) is exact for polyhedral cones (μ = 0 or 2D) but took 500 s
against 22 s for the conic solve on a 3000-grain 2D deposition. Interior-point solutions are
accurate only to about the square root of the duality gap near active
constraints, so the network is made exact. In 2D the least-norm problem is
first solved exactly on the active set read off the interior point, and kept
when its own multipliers certify it optimal (below); otherwise, and in 3D,
from the interior point's multipliers ``y`` of the balance rows: the least-norm network is the
projection of ``Aᵀy`` onto the cones for the ``y`` maximising the concave
dual, and semismooth Newton steps on it (one sparse symmetric factorisation
of ``A J Aᵀ`` each, J the projection's Jacobian) reach balance in one or two
steps; the network is then in the cones and optimal by construction, with no
active set guessed (on a 10⁴-grain 2D deposition reading the active set off
the interior point had made one near-degenerate contact bound, 4e-3 away
from the optimum; in 3D the face-restricted polish was optimal only to the
interior point's accuracy, ~1e-6 of the weight). Failing that, the active set is read off
(at the widest gap of the constraint values) and the least-norm problem
solved exactly on it; in 3D, failing that, by Newton steps within the
active faces (one factorisation serving all rounds); failing all,
alternating projections between the balance equations and the cones. Either way, balance to 1e-9
of the largest weight, f_n ≥ 0 and the cones are checked before a network
is returned.

Conventions: the force of a contact is the force *by* ``i`` *on* ``j``
(normal form of :mod:`granet.io`); walls and the floor are fixed bodies; the
floor is a plane perpendicular to ``down`` touching each ``pk.on_floor``
grain at its lowest point along ``down``.
"""

from ._ensemble import ForceEnsemble, ensemble
from ._residual import residual
from ._solve import ForceBalanceError, solve

__all__ = ["solve", "ensemble", "residual", "ForceEnsemble", "ForceBalanceError"]

#!/usr/bin/env python3
"""Mutation testing of granet's core pipeline with mutmut 3 (slow: not run in CI).

Each *group* below names the core modules to mutate and the tests that must
kill their mutants. For every group the script writes a temporary
``setup.cfg`` with a ``[mutmut]`` section (its own ``mutants_dir`` under
``build/mutation/``, so results are cached per group), runs ``mutmut run``,
and prints the surviving mutants (minus the accepted equivalent ones listed in
``EQUIVALENT``, each with its reason) and the surviving fraction.

Usage::

    pip install -e ".[mutation]"             # mutmut 3
    python tools/mutation.py                  # every group (hours on 2 cores)
    python tools/mutation.py loads layering   # some groups
    python tools/mutation.py loads --show     # also print each survivor's diff
    python tools/mutation.py --list           # the groups

Notes
-----
* mutmut 3 does not mutate decorated functions, so the numba kernels
  (``@nb.njit``) are not mutated; their Python callers are. Tests for the
  kernels are their exact-value tests (e.g. the solvers agree, the layer
  theorem).
* mutmut forks one worker per mutant from a process that has run the tests
  once, so numba compiles each kernel once per run, not once per mutant.
* The tests run without pytest-xdist (mutmut runs them in-process), with the
  ``slow`` and ``realdata`` marks deselected.
* A survivor is a place where a bug would ship: add a test with an input that
  tells the mutant from the original, or, when no input can (an equivalent
  mutant), add it to ``EQUIVALENT`` with the reason.
* mutmut caches which tests call which function. A function added to a module
  (or renamed) is not seen by unchanged tests until the stats are collected
  again: after such a change run the group with ``--clean``, or its mutants
  survive for want of the tests that would kill them.
* Under mutmut every function of the mutated modules is wrapped in a
  trampoline, which adds stack frames: the stack level of a warning (the line
  it names) can only be checked in the plain test run.
* Each output line per module gives total, killed, timeouts and survived
  (equivalent ones included); the surviving fraction is the non-equivalent
  survivors over the total.
* After adding tests, ``--survivors`` runs only the cached survivors, timeouts
  and unchecked mutants again (a new test cannot un-kill a mutant), and every
  mutant of a function edited since the cached run (mutmut numbers its new
  mutants afresh, so the old verdicts do not apply).
* ``--survivors --only GLOB`` (repeatable) restricts that run to the mutants whose names match,
  e.g. ``'granet.network._setvoronoi_faces.*'``: the modules of a group stopped for time can be
  finished one at a time (the others keep their verdicts, "not checked" included).
  ``--only GLOB`` alone runs only the matching mutants (a first run of some functions of a
  group; the others are "not checked").
* A timeout (the mutant hangs, e.g. a pointer-doubling loop that never ends) is
  counted as detected, apart from the kills.

Measured
--------
The weights groups, ``--children 2``, 2 cores shared with five other
sessions (load average 8-14), 15 December 2026. Before: the first run of each
group (loads and propagate on the code and tests as they stood; plan and result
already with tests/weights/test_propagate_values.py); after: the final run
(``--clean`` for loads, whose functions changed).

==========  ==================================  =========================================
module      before: total / killed /            after: total / killed / timeouts /
            survived (equivalent) / fraction    survived (equivalent) / fraction
==========  ==================================  =========================================
_loads      198 / 173 / 25 (4) / 10.6 %         250 / 242 / 2 / 6 (6) / 0.0 %
_propagate  404 / 318 / 86 (9) / 19.1 %         356 / 344 / 0 / 12 (12) / 0.0 %
_plan       248 / 198 / 50 (16) / 13.7 %        234 / 207 / 0 / 27 (27) / 0.0 %
_result     50 / 37 / 13 (4) / 18.0 %           35 / 35 / 0 / 0 (0) / 0.0 %
==========  ==================================  =========================================

A group runs in 3 to 20 minutes on the busy machine (propagate is the longest).

The other core groups: mutmut 3.10, ``--children 1``, the same busy machine
(load 8-15), 15 December 2026; "not checked" are mutants a run stopped for
time did not reach.

============= ======= ====== ======== ========= ========== ===========
group         mutants killed timeouts surviving equivalent not checked
============= ======= ====== ======== ========= ========== ===========
chains          973    868      2        3         100          0
layering        610    549      0        0          61          0
tables         1112    758      0       67          28        259
transmissions  1670     70      0       63           3       1534
============= ======= ====== ======== ========= ========== ===========

* chains (``analysis/_chains.py``): the 3 survivors (a layer-code base that
  only three chains in one layer expose; Peters' second direction test summed
  over all contacts) have tests since (test_chain_layers_when_every_grain_is_in_layer_0,
  test_peters_link_tests_each_contact_on_its_own), not re-measured: 0.3 %.
* layering (``layering/_layers.py``): complete, 0 survivors after
  tests/layering/test_report_values.py (the 23 of the first run were all in
  Layering.report's thresholds and messages).
* tables (``io/_tables.py``, now ``io/tables/_normal.py``): the run with the new
  tests was stopped with 259 mutants unchecked; of the 853 checked, 67 survive (7.9 %) with the
  equivalents above. About 40 of them (messages of the wall-force warning,
  row labels without a file, the floor and down options, the gravity
  warning's stack level) are targeted by tests added after that run started;
  still open: check_grains' non-finite coordinate message, branch/contact-point
  vectors that differ from the centre direction, the pulling-force threshold
  (exactly 10 contacts, exactly half pulling), ``tangential`` and ``packing``
  passed on to the wall forces and to K.
* transmissions: only 136 of 1670 mutants checked (stopped for time); 27 of
  the 63 survivors have no test in the group's selection (``Transmission``'s
  reprs, ``with_w0``). network (the navigation map, set Voronoi) was not run.
* tables, re-measured on a quiet machine (``--children 2``): a complete fresh run
  gave 1112 mutants, 168 surviving (27 equivalent), 12.7 %; after
  tests/io/test_tables_vectors.py (normal sources, the pulling-force thresholds,
  wall forces with/without ft, file/line/row in every check's message) and
  ``--survivors``: 1036 killed, 76 surviving of which 30 equivalent: **4.1 %**.
  Left: mostly message arguments of the on_floor/bool check, the image-distance
  factor 1.5 (a pair between 1.5 and 2.5 radii sums apart), dtype no-ops.
* graph (``network/_graph.py``, ``network/_contacts.py``), ``--children 1``/``2``,
  quieter machine: first run 458 mutants, 97 surviving (21.2 %), 1 equivalent;
  after tests/network/test_contacts_values.py (``--clean``): 455 mutants, 429
  killed, 0 timeouts, 1 surviving (since named equivalent: ``per = None`` in
  ``_tree``), 25 equivalent: 0.0 %.
* build (``transmissions/_build.py``, ``_rules.py``, ``_order.py``, ``_csr.py``; the
  "transmissions" group without ``_transmission.py``), mutmut 3.10, ``--children 1``, 2 cores
  shared with other sessions (load average 4.8-6.8), 21-22 December 2026, about 10 minutes
  per complete run. Before: the first run (the code of main with the ``attrs["normal"]`` shape
  check, the tests of main); after: ``--clean`` on the final code, then ``--survivors``.

  ==========  ==================================  ==================================  module      before: total / killed /            after: total / killed / timeouts /
              survived (equivalent) / fraction    survived (equivalent) / fraction
  ==========  ==================================  =========================================
  _build      537 / 426 / 111 (8) / 19.2 %        537 / 526 / 0 / 11 (11) / 0.0 %
  _rules      304 / 236 / 68 (8) / 19.7 %         336 / 306 / 0 / 30 (29) / 0.3 %
  _order      139 / 87 / 52 (11) / 29.5 %         102 / 88 / 0 / 14 (14) / 0.0 %
  _csr        38 / 28 / 10 (0) / 26.3 %           38 / 36 / 0 / 2 (2) / 0.0 %
  ==========  ==================================  =========================================

  The tests: tests/transmissions/test_build_values.py and test_order_values.py. _order lost
  ``topological_levels`` (unused since the compiled CSR; its 37 mutants had no test);
  _rules' balance fallback became the least-distance NNLS (more mutants). The one
  survivor, ``s[s >= 0]`` in balance_fractions, is "suspicious", not equivalent: it sends
  grains without supports to scipy's nnls with zero columns, which aborts the process
  (double free), so the tests do detect it (since 23 December _nonneg_balance answers "no
  supports" itself and a test kills the mutant; see below).
* transmission (``transmissions/_transmission.py`` alone; the other transmissions modules
  are separate groups), mutmut 3.10, ``--children 1``, 2 cores shared with other sessions,
  21-22 December 2026. First run (load 5-7, 20 min wall): 825 mutants, 595 killed, 0
  timeouts, 230 surviving (11 equivalent), 26.5 %; 18 of them had no test in the selection
  (the reprs, ``_id_of``). After tests/transmissions/test_transmission_values.py and the
  fixes it led to (export kept the packing's w0/flags over the transmission's, text floor
  flags read as True on import, ``from_arrays(True, ...)``, a float id in check_strict's
  message), two ``--survivors`` passes and a complete ``--clean`` run (load 4-11, 774 s
  wall, 293 s CPU): **777 mutants, 753 killed, 0 timeouts, 24 surviving, all 24 equivalent:
  0.0 %** (dtype no-ops, a repeated edge never at position 0, the recounted in-degrees,
  ``None`` stored as False, one spare slot in the condensation's out-flow).
* navmap (``network/_navigation.py``, ``network/_nav_*.py``), mutmut 3.10,
  ``--children 1``, 2 cores shared with two other mutation runs (load average
  5-12), 21-22 December 2026, on main 0e5bba7 (before the set/tilted-down
  boundary change of ``setbound``). 1901 mutants; the run was stopped for time
  after 600 (in the order mutmut takes them; not reached: 366 of _navigation's
  383, all 96 of _nav_bw's Python callers, most of _nav_slabs, _nav_points,
  _nav_images, _nav_surface). First run, of the 600: 441 killed, 2 timeouts, 157
  surviving, 55 equivalent by the list as it ended: 17.0 %. After
  tests/network/test_nav_helpers.py, test_nav_surface.py and
  test_navigation_options.py, the checked survivors run again (twice, the second
  time only the non-equivalent ones): 531 killed, 4 timeouts, 65 surviving of
  which 63 equivalent: **0.3 % of the checked** (per module: _nav_tess 1.0 %,
  every other 0.0 %). The two left, both in ``_qhull``: trying qhull without
  ghosts already from D+1 points (``>= D - 2``), which would *keep* the hull
  pair of three nearly collinear grains that the ghost corners take away (see
  test_four_grains_keep_every_voronoi_pair for D+2: a real limitation, left
  alone), and the ghost pad 11
  for 10, which only moves where that happens. The setvoronoi group was not run.

  ==============  ======= ======= ====== ======== ========= ==========
  module          mutants checked killed timeouts surviving equivalent
  ==============  ======= ======= ====== ======== ========= ==========
  _nav_images       158      27     25      0         2          2
  _nav_points       289      63     60      0         3          3
  _nav_slabs        318      68     62      3         3          3
  _nav_surface      215      80     65      1        14         14
  _nav_tess         290     193    170      0        23         21
  _nav_verify       152     152    140      0        12         12
  _navigation       383      17      9      0         8          8
  _nav_bw            96       0      0      0         0          0
  ==============  ======= ======= ====== ======== ========= ==========

* setvoronoi (``network/_setvoronoi*.py``) and navmap, continued: mutmut 3.10, ``--children 1``,
  2 cores shared with three other mutation runs and a CI run (load average 5-8), 23 December
  2026, main 1d8e036 plus this branch's tests (_nav_images' second pass on main ad43833). The
  first setvoronoi run was stopped after 891 of 1621 mutants (56 min wall; its mutants of
  ``_certified_pairs``, ``set_edges`` and the functions every set-Voronoi test calls take 10-40 s
  each); what it had not reached was then run, per
  module, with ``--survivors --only`` (new option) together with the survivors, after
  tests/network/test_setvoronoi_values.py (the bisector crossing against brentq, the samples,
  circumcentres, chunks, slab cuts against a loop over columns, one slab and the closure check
  against brute force, the ridge measures against scipy's Voronoi, far-pair face points and the
  cell grid by hand) and a second pass for three survivors of tests added during the first.
  _nav_bw and _nav_images were run as the groups ``navmap_bw`` and ``navmap_images`` (navmap one
  module at a time, same tests), then again with ``--survivors`` after the Morton-order and
  five-point tests in test_nav_bw.py and the floor-mirror, jitter and periodic-image tests in
  test_nav_helpers.py.
  Fractions are of the checked mutants; "before" is the first run with the list of equivalents
  as it ended.

  =====================  ======================================  ======================================
  module                 before: mutants / checked / killed /    after: mutants / checked / killed /
                         timeouts / surviving (equivalent) / %   timeouts / surviving (equivalent) / %
  =====================  ======================================  ======================================
  _setvoronoi_slabs      343 / 343 / 276 / 0 / 67 (32) / 10.2 %  343 / 343 / 310 / 0 / 33 (31) / 0.6 %
  _setvoronoi_faces      not reached                             72 / 72 / 64 / 0 / 8 (8) / 0.0 %
  _setvoronoi_exact      not reached                             57 / 57 / 56 / 0 / 1 (1) / 0.0 %
  _setvoronoi, six of    392 / 392 / 305 / 1 / 86 (36) / 12.8 %  392 / 392 / 357 / 5 / 30 (30) / 0.0 %
  its twelve functions
  _setvoronoi,           283 / 156 / 139 / 0 / 17 (4) / 8.3 %    not re-run
  _certified_pairs
  _nav_bw                96 / 96 / 67 / 0 / 29 (8) / 21.9 %      96 / 96 / 88 / 0 / 8 (8) / 0.0 %
  _nav_images            158 / 158 / 126 / 0 / 32 (12) / 12.7 %  158 / 158 / 146 / 0 / 12 (12) / 0.0 %
  =====================  ======================================  ======================================

  The six functions of _setvoronoi: in_chunks, surface_distance, bisector_crossing,
  ridge_measure, _key_pairs, _tuple_pairs (the 5 timeouts are bisections that never end:
  a span that stops growing, a stopping width finer than the floats). Not reached in
  _setvoronoi (601 mutants): the rest of _certified_pairs (127), set_edges (134),
  _edge_conflicts (101), surface_samples (152), _counts (48), _circumcentres (39) (the last
  three have value tests since, not measured). Left: ``_slab``'s emptiness tolerance with 1 for
  ``tol_len**2`` (a sample between 1e-9 (r2 + 1) and 1e-9 (r2 + L^2) inside a slab simplex's
  sphere tells them apart: no test builds one) and ``slab_simplices`` giving the second-highest
  slab no top (a void taller than the overlap, where the original declines and the mutant
  still closes up); of _certified_pairs' 13 checked survivors, the CSR adjacency (used only for
  balls reaching far outside the packing), the vertex-tuple deduplication (no test packing
  proposes one tuple twice), ``tol = 1e-9 / rmean`` (the length-unit test does not tell it),
  ``sr[:, 0] <= n_grains``, ``stats["edge_conflicts"]`` (no test reads it) and the edge check's
  thread count (speed only); tests added since kill ``(simp <= s)`` (collinear one-sample
  grains) and ``stats["vertices"]`` (run alone, not re-measured). ridge_measure in 3D relied on qhull listing any two points in the
  same order in every simplex (another order double-counted fan triangles): it now orients each
  edge from its lower point number (measured before that one-line change).
  navmap on the current code: _nav_bw and _nav_images complete (above); _navigation,
  _nav_points, _nav_slabs, _nav_surface, _nav_tess were not run (a navigation_map mutant costs
  ~30 s: 36 of _navigation's 404 took 25 min), _nav_verify's complete table above is of
  unchanged code.

* Re-measured on the code after the speed work of 21-23 December (propspeed, buildspeed),
  mutmut 3.10, ``--children 1``, 23 December 2026, 2 cores shared with a second mutation run
  and a benchmarking session (load average 4-7); every run ``--clean`` (fresh stats), then the
  survivors classified: a test where an input tells the mutant apart, else an equivalent with
  its reason. "Suspicious" mutants whose tests aborted the process (SIGABRT) now count as
  detected (``CRASH``).

  ============  ================================  ================================
  group         first run: total / killed /       after: total / killed / timeouts /
                surviving (equivalent) / %        surviving (equivalent) / %
  ============  ================================  ================================
  build         1181 / 1096 / 85 (56) / 2.5 %     1297 / 1202 / 0 / 95 (95) / 0.0 %
  plan          313 / 276 / 37 (27) / 3.2 %       330 / 286 / 0 / 44 (44) / 0.0 %
  transmission  857 / 806 / 51 (23) / 3.3 %       853 / 808 / 0 / 45 (45) / 0.0 %
  propagate     356 / 344 / 12 (12) / 0.0 %       (the same run)
  result        36 / 36 / 0 (0) / 0.0 %           (the same run)
  chains        996 / 889 / 105 (100) / 0.5 %     992 / 890 / 2 / 100 (100) / 0.0 %
  tables        1112 / 1036 / 76 (30) / 4.1 %     1112 / 1075 / 0 / 37 (37) / 0.0 % (*)
  ============  ================================  ================================

  transmission: the first run is of the merged code; the compiled edge check's path choice
  could skip the refusal of a linear rule without fractions on large arrays (tested since,
  both id orders), the rest chooses between exact paths (named); "after" is ``--survivors``
  (every mutant of the edited ``__init__`` again), about 7 minutes at ``--children 2``.
  build: the first run is of main 1d8e036 (its _csr survivors were allocation dtypes and
  sizes of scratch arrays, and the bucket-path switch); ``s[s >= 0]`` in balance_fractions
  (scipy's nnls aborts the process on a matrix without columns) is now refused by
  ``_nonneg_balance`` itself, and test_balance_reports_no_failure_for_grains_without_supports
  kills it. "after" is the code with buildspeed merged (the compiled edge check, fused Kahn
  records, the first sweep inside Kahn's sort): its 39 _csr survivors are scratch dtypes,
  spare slots and choices between two exact paths, all named above. plan: the same code; its
  survivors choose which sweep runs or whether the sort's first sweep is taken
  (bit-identical weights). chains: the new survivors were Peters' direction test on a
  contact's second grain (summed over all contacts) and the tie ranking's fallback for ids
  of mixed types, which Packing now refuses by name (it escaped as numpy's TypeError).
  tables: the survivors were mostly the file, line, grain and column named in the checks'
  messages (tests/io/test_tables_locations.py pins them). (*) ``--survivors`` after that file
  left 1112 / 1072 / 0 / 40 (36) / 0.4 %: three mutants of the "do not touch" error's file
  line, killed by a test added after that run (checked by hand, not re-measured), and one
  named equivalent since (wall_forces_from_rows of no rows).

* navmap_surface, navmap_points, navmap_slabs and setvoronoi (its six functions not measured
  before), fresh runs of 23 December 2026 (``--children 1``), survivors classified from those
  runs' diffs: a test where an input tells the mutant apart (each checked by applying the
  mutant's line by hand: the test fails, and passes on the original), else an equivalent
  above; not re-measured with mutmut. Non-equivalent survivors of the runs -> killed by a new
  test / named equivalent / left (of all mutants): _nav_surface 12 -> 6 / 6 / 0 (0.0 %),
  _nav_points 30 -> 20 / 9 / 1 (0.3 %), _nav_slabs 42 -> 5 / 33 / 4 (1.3 %), _nav_tess 18 ->
  7 / 8 / 3 (1.0 %), _setvoronoi's six functions 99 -> 49 / 46 / 4 (0.5 % of 757);
  navmap_navigation was not reached. Left: _qhull's two (above), the lower-facet tolerance's
  own boundary (``<= -1e-12``), the two-sided band's ghost test with
  ``x.shape[1]`` (no input found where its model check removes a simplex), a tile's certified
  region widened (``(k + 2) * width``, ``(k + 1) / width``: a sphere reaching rows the tile
  lacks, which no test builds), the tile rows' sort order (a perfect lattice's cocircular
  diagonals follow qhull's input order: 104 against 101 diagonals on a 20 x 6 square
  lattice, a tie either way), the repair's reach (+-2 spacings, 3 spacings) and cluster slack
  (they bound a search whose every result is an exact empty ball). Many of the survivors
  were paths no test reached: the CSR fallback of huge balls, collinear (status 3)
  proposals, edge conflicts, two certified vertices without a common face, the regular
  triangulation of radical faces, the periodic retry of a degenerate band, the compiled
  Bowyer-Watson choice in 3D.

  The first runs, per module (mutmut 3.10, ``--children 1``, 2 cores shared with a second
  mutation run and a benchmarking session, 23 December 16:26-17:50; "left" after the
  classification above, as a fraction of all the module's mutants):

  ==================  ======= ======= ====== ======== ========= ===== =====================
  module              mutants checked killed timeouts surviving (eq.) left after
  ==================  ======= ======= ====== ======== ========= ===== =====================
  _nav_surface          215     215    186      1        28      16   0 (0.0 %)
  _nav_points           289     289    255      0        34       4   1 (0.3 %)
  _nav_slabs            318     318    270      3        45       3   4 (1.3 %)
  _nav_tess             290     290    249      0        41      23   3 (1.0 %)
  _setvoronoi, six      757     757    650      0       107       8   4 (0.5 %)
  of its functions
  _navigation           408     408    371      0        37       8   5 (1.2 %)
  ==================  ======= ======= ====== ======== ========= ===== =====================

  (_setvoronoi: ``_certified_pairs``, ``set_edges``, ``_edge_conflicts``, ``surface_samples``,
  ``_counts``, ``_circumcentres``, run with ``--only``; its other six functions are in the
  table of the earlier run above. _navigation: stopped at 38 of 408 while sharing the cores,
  then finished quiet with ``--survivors --children 2`` (18:22-18:29, on main afbb207 with
  the helper's tests); of its 29 non-equivalent survivors two are killed by
  test_fewer_than_two_grains_have_an_empty_navigation_map (checked by hand: the face array
  of no pairs, the mean radius of no grains), 22 are named (threads, a wider image band,
  values overwritten before they are read, the progress bar, Neighbours' own int64 (P, 2)
  table), and five are left: the degenerate retry's method, floor height and faces
  (``point_keys(pk, None, ...)``, ``base`` None, ``faces`` None: a periodic packing whose
  one-sided band needs ghosts, with radii that make radical and point faces differ, a floor,
  or faces asked for; no test builds one) and 3D's default resolution (1.0 or 2.5 for 1.5:
  the certified pairs should not depend on it, but the collinear false pair of
  test_collinear_row_keeps_the_pairs_without_a_vertex shows that they can).)

  Confirmed with mutmut (``--survivors --children 1``, 18:32-18:45, main 34b7112, the
  machine otherwise quiet): _navigation 408 / 373 killed / 30 equivalent / 5 left (1.2 %),
  _nav_surface 215 / 193 killed / 1 timeout / 21 equivalent / 0 left (0.0 %), _nav_points
  289 / 275 killed / 13 equivalent / 1 left (0.3 %): exactly the classification by hand.
  _nav_slabs, _nav_tess and _setvoronoi's six functions are the hand classification, not
  re-measured.

* Re-measured after the speed work of this evening (dc309cc..86366fc: ``_plan`` rows in
  order with ids as targets, the spare copy of w0, ``sender_csr``'s per-bucket counting and
  direct fill, Kahn's sort taking the in-degrees, the report's tables made when read): the
  changed functions first (``--clean --only``), then ``--survivors`` after the new tests,
  which also ran every mutant the first run had not checked, so "after" is the whole group
  on the current code (mutmut 3.10, ``--children 1``, 23 December 17:13-18:30):

  ============  ====================================  ==========================================
  group         changed functions: checked / killed   after, whole group: total / killed /
                / surviving (equivalent) -> new       surviving, all equivalent / %
                tests, named equivalent
  ============  ====================================  ==========================================
  plan          170 / 149 / 21 (4) -> 0, 17           368 / 316 / 52 / 0.0 %
  propagate     231 / 212 / 19 (7) -> 1, 11           379 / 356 / 23 / 0.0 %
  build         185 / 164 / 21 (6) -> 2, 13           1332 / 1237 / 95 / 0.0 % (2 crashed)
  transmission  527 / 494 / 33 (21) -> 1, 11          918 / 872 / 46 / 0.0 %
  ============  ====================================  ==========================================

  The new tests: a bad w0 named on every propagation method and with a load (the
  non-sweeping paths' name argument), exactly 2**16 grains through ``from_arrays`` (the edge
  check and the scatter must agree on the buckets at the threshold), and a report table
  already read replaced when a clone's fractions change it (``_defer``). The equivalents:
  the spare copy handed to the sweep or not, prefetch hints, scratch sizes and dtypes,
  recounted in-degrees, the sort chosen for a CSR both sorts give alike.
"""

import argparse
import ast
import difflib
import fnmatch
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: group -> (modules to mutate, tests that cover them)
# the weights tests without the DEM references (data files; their cycles are also planted
# in test_cycles) and without the 30 s gravity-frame packings: every weights mutant is killed
# by these in seconds
WEIGHTS_TESTS = ["tests/weights/test_propagate.py", "tests/weights/test_propagation_result.py",
                 "tests/weights/test_conservation_check.py", "tests/weights/test_cycles.py",
                 "tests/weights/test_propagate_values.py", "tests/weights/test_plan.py"]
# the navigation-map tests without the 60 s periodic set-Voronoi copies and the 16 s threaded
# certification; navmap also without the 2-9 s 3D set-Voronoi and compiled-kernel cases (their
# 2D or smaller twins stay): a survivor reruns every test that covers it
NAV_TESTS = ["tests/network/test_navigation.py", "tests/network/test_nav_bw.py",
             "tests/network/test_nav_periodic.py", "tests/network/test_setvoronoi_slabs.py",
             "tests/network/test_nav_helpers.py", "tests/network/test_nav_surface.py",
             "tests/network/test_navigation_options.py", "tests/network/test_nav_boundary.py",
             "tests/network/test_setvoronoi_values.py",
             "--deselect", "tests/network/test_nav_periodic.py::test_one_periodic_axis_in_3d_equals_copies_along_it[set]",
             "--deselect", "tests/network/test_setvoronoi_slabs.py::test_certification_in_chunks_on_threads_changes_nothing"]
NAVMAP_TESTS = NAV_TESTS + [
    a for t in (
        "test_navigation.py::test_set_voronoi_matches_brute_force_grid[3-125-0.09]",
        "test_navigation.py::test_converged_in_resolution[3-250-resolutions1]",
        "test_nav_bw.py::test_delaunay_equals_qhull[0]",
        "test_setvoronoi_slabs.py::test_slabs_give_the_cross_simplices_of_one_triangulation[3-1500]",
        "test_setvoronoi_slabs.py::test_navigation_map_does_not_depend_on_the_slabs[3-1200]")
    for a in ("--deselect", f"tests/network/{t}")]
GROUPS = {
    "loads": (["granet/weights/_loads.py"],
              ["tests/weights/test_loads_values.py", "tests/weights/test_loads_tilted.py",
               "tests/weights/test_propagate.py::test_loads",
               "tests/packing/test_gravity_frame.py::test_point_load_takes_the_first_grain_along_a_tilted_ray"]),
    "propagate": (["granet/weights/_propagate.py"], WEIGHTS_TESTS),
    "plan": (["granet/weights/_plan.py"], WEIGHTS_TESTS),
    "result": (["granet/weights/_result.py"],
               ["tests/weights/test_propagation_result.py", "tests/weights/test_propagate.py",
                "tests/weights/test_propagate_values.py"]),
    "layering": (["granet/layering/_layers.py"], ["tests/layering"]),
    # propagate(method="layers") (moved from weights/_propagate.py: x__by_layers before)
    "layer_solve": (["granet/layering/_solve.py"], [*WEIGHTS_TESTS, "tests/layering"]),
    "transmissions": (["granet/transmissions/*"], ["tests/transmissions", "tests/weights"]),
    # orienting, the rules, the topological order and the CSR's Python callers (not _transmission.py)
    "build": (["granet/transmissions/_build.py", "granet/transmissions/_rules.py",
               "granet/transmissions/_order.py", "granet/transmissions/_csr.py"],
              ["tests/transmissions", *WEIGHTS_TESTS]),
    # Transmission itself; without the 3D deposition (26 s) and the planted cycles (14 s), whose
    # kills the small exact cases make too, and the seeded random rule (a _rules test)
    "transmission": (["granet/transmissions/_transmission.py"],
                     ["tests/transmissions", "tests/weights/test_propagate.py",
                      "tests/weights/test_propagation_result.py", "tests/weights/test_conservation_check.py",
                      "tests/weights/test_cycles.py", "tests/weights/test_propagate_values.py",
                      "tests/weights/test_plan.py",
                      "--deselect", "tests/transmissions/test_transmission.py::"
                      "test_supports_orientation_on_3d_deposition_conserves_and_has_D_supports",
                      "--deselect", "tests/transmissions/test_transmission.py::test_random_rule_is_seeded_dirichlet",
                      "--deselect", "tests/weights/test_cycles.py::test_planted_cycles_solve_to_the_sparse_direct_solution"]),
    # (the slowest tests of these files add no kill the synthetic tables do not make: deselected)
    "tables": (["granet/io/tables/_normal.py"],
               ["tests/io/test_tables.py", "tests/io/test_tables_vectors.py", "tests/io/test_csv.py", "tests/io/test_write_alignment.py",
                "tests/io/test_pegs.py", "tests/io/test_pegs_tangential.py", "tests/io/test_tables_helpers.py",
                "tests/io/test_from_tables_options.py", "tests/io/test_tables_locations.py",
                "--deselect", "tests/io/test_tables.py::test_measured_fractions_follow_vertical_force_components",
                "--deselect", "tests/io/test_csv.py::test_any_float_survives_a_round_trip",
                "--deselect", "tests/io/test_write_alignment.py::test_graphml_keeps_each_edge_with_its_attributes"]),
    "network": (["granet/network/*"], ["tests/network"]),
    # the navigation map and its point tessellations
    "navmap": (["granet/network/_navigation.py", "granet/network/_nav_*.py"], NAVMAP_TESTS),
    # navmap one module at a time (the same tests), for runs that cannot do all of it at once
    **{"navmap_" + m.removeprefix("_nav_").removeprefix("_"): ([f"granet/network/{m}.py"], NAVMAP_TESTS)
       for m in ("_navigation", "_nav_bw", "_nav_images", "_nav_points", "_nav_slabs", "_nav_surface",
                 "_nav_tess", "_nav_verify")},
    # the set Voronoi tessellation (surface samples, certification, slabs)
    "setvoronoi": (["granet/network/_setvoronoi*.py"], NAV_TESTS),
    # the graph types and the geometric contacts alone (the navigation map is most of "network")
    "graph": (["granet/network/_graph.py", "granet/network/_contacts.py"],
              ["tests/network/test_contacts.py", "tests/network/test_contacts_values.py", "tests/network/test_graph.py",
               "tests/transmissions/test_transmission.py"]),
    "chains": (["granet/analysis/_chains.py"],
               ["tests/analysis/test_chains_focalisation.py", "tests/analysis/test_chains_values.py"]),
}

#: Accepted survivors (equivalent mutants): (function, mutated line, reason[, original line]). A
#: survivor is accepted when its function (mutmut's name without the
#: ``__mutmut_N`` suffix, e.g. ``x_point_load`` or ``xǁLayeringǁtable``) and
#: the mutated line (stripped) match; "*" as function matches any function of
#: the group. Matching on the line, not on mutmut's numbering, keeps the list
#: valid when other lines of the function change.
EQUIVALENT = [
    # numpy reads dtype None as float64, and np.asarray without a dtype keeps the
    # float/int64 arrays these calls receive (int inputs promote in the arithmetic)
    ("*", re.compile(r"\.astype\(None\)"), "astype(None) is astype(float64)"),
    ("*", re.compile(r"np\.asarray\([^()]*, (None)?\)"),
     "the array is already of that dtype (or promotes identically in the arithmetic)"),
    ("*", re.compile(r"np\.asarray\(position, (dtype=None)?\)"),
     "positions are numbers; an int or bool position promotes to float in the subtraction"),
    ("x_shells", re.compile(r"np\.full\(C\.n_grains, -1, (None)?\)"),
     "np.full with the int fill value -1 makes an int64 array without the dtype"),
    # the layer theorem check: closure puts every sender of a layer's grain into that layer or
    # an earlier one, so a transmission never goes back (ld < ls): the guards on that case
    ("x__check_theorem", re.compile(r"skip = \(ls >= 0\) & \(ld (> 0|>= 1)\) & \(\(ld - ls < 0\) \| \(ld - ls > 1\)\)"),
     "ld = 0 with a skip needs ld < ls, a backward transmission, which the closure rules out"),
    ("x__check_theorem", re.compile(r"skip = \(ls >= 0\) & \(ld >= 0\) & \(\(ld \+ ls < 0\) \| \(ld - ls > 1\)\)"),
     "ld - ls < 0 (a backward transmission) never holds, see above"),
    ("x_load_set", re.compile(r"np\.ndim\(spec\[1\]\) == 0"),
     "differs only for a 2-tuple of a number and a list, which both versions reject"),
    # np.errstate only silences the warnings of 0/0 and x/0; the values are the same
    ("*", re.compile(r"np\.errstate\("), "errstate only silences warnings"),
    # bincount over groups that are never empty up to the largest label
    ("xǁLayeringǁtable", re.compile(r"np\.bincount\((el_l|gl\[gl >= 0\])(, weights=[^,]+)?, \)"),
     "every layer 0..L-1 has at least one grain and one element, so the counts have length L"),
    ("xǁLayeringǁtable", re.compile(r"^\)$"),
     "the w0 bincount over elements: every element has a grain, so its length is n_elements"),
    ("x__degeneracy", re.compile(r"el = np\.bincount\(np\.asarray\(lay\.element_layer\), \)"),
     "every layer 0..L-1 has at least one element, so the counts have length L"),
    ("xǁLayeringǁ__init__", re.compile(r"np\.bincount\(element\[reached\], \)"),
     "every element has at least one grain, so the sizes have length n_elements"),
    ("xǁLayeringǁelement_weights", re.compile(r"W = np\.bincount\(el\[reached\], weights=w0\[reached\], \)"),
     "every element has at least one grain, so W has length n_elements"),
    # shells: C's matrix is symmetric with unit entries
    ("x_shells", re.compile(r"dijkstra\(C\.matrix, (directed=(None|True|False), )?indices=s, "
                            r"(unweighted=(None|True|False), )?min_only=True\)"),
     "C.matrix is symmetric with unit entries: directed/unweighted do not change the distances"),
    # mutmut calls every function of a mutated module through a trampoline: one more frame, so
    # under mutmut stacklevel + 1 names the test itself, as stacklevel names the caller in a plain run
    # (the tests check that a warning names a frame outside granet: stacklevel 1 is caught)
    ("x_from_tables", re.compile(r"GranetWarning, stacklevel=3\)$|^stacklevel=3\)$"),
     "stacklevel 3 for 2: mutmut's trampoline frame makes both name a frame outside granet"),
    ("x__warn_degenerate", re.compile(r"GranetWarning, stacklevel=4\)$"),
     "stacklevel 4 for 3: mutmut's trampoline frame makes both name a frame outside granet"),
    # io.tables._normal (io._tables before the io split)
    ("x_from_tables", re.compile(r"key = np\.minimum\(a, b\)\.astype\(np\.int64\) (\* n - |/ n \+ )np\.maximum\(a, b\)"),
     "min * n - max and min / n + max are one-to-one on pairs 0 <= min <= max < n, like min * n + max: "
     "the same duplicates"),
    ("x_from_tables", re.compile(r"^wall = (None|np\.zeros\(0, (None)?\)|np\.zeros\(1, bool\))$|"
                                 r"else np\.zeros\(0, (None)?\)$"),
     "wall (and the empty names) are read only when a contacts table is given, which sets wall"),
    ("x_from_tables", re.compile(r"^pk_floor = None$"),
     "in the wall: branch on_floor is given, and Packing takes given flags whatever floor says",
     re.compile(r'^pk_floor = "auto"$')),
    ("x_from_tables", re.compile(r"Contacts\(pk\.n, np\.zeros\(\(0, (2|3)\), (None)?\), packing=pk\)"),
     "an empty pair array of any dtype or width becomes the (0, 2) int64 pairs"),
    ("x_from_tables", re.compile(r"^return pk, Contacts\(pk\.n, np\.zeros\(\(0, 3\), np\.int64\), packing=pk\), None$"),
     "an empty pair array of any width becomes the (0, 2) int64 pairs"),
    ("x_from_tables", re.compile(r"^f[nt] = cg\[\"f[nt]\"\]\.to_numpy\(None\) if \"f[nt]\" in cg\.columns else None$"),
     "check_contacts made fn and ft float64"),
    ("x__frame", re.compile(r"^cols = \{k: \(v\.to_numpy\(\) if (\(isinstance\(v, pd\.Series\) and v\.index is not like\.index\) "
                            r"and False|isinstance\(v, pd\.Series\) and v\.index is like\.index) else v\)$"),
     "every Series the checks pass has the labels of the table checked, in its order (its own columns, or made "
     "from them element-wise): pandas aligning it on those labels gives the same column as its "
     "values; the conversion only spares the alignment"),
    ("x_from_tables", re.compile(r"^wf = wall_forces_from_rows\(c\[wall\], ids, dim, tangential\) if \(wall\.any\(\)\) or True else None$"),
     "wall_forces_from_rows returns None for no rows, as the guard does"),
    ("x_check_contacts", re.compile(r"^out\[c\] = v = to_numeric\(contacts, c, c, required=None\)$"),
     "to_numeric reads required only as a truth value: None is False"),
    ("x_floor_walls", re.compile(r"\(\"max\" if g\[k\] >= 0 else \"min\"\)"),
     "g[k] is the largest |component| of a non-zero vector, so it is never 0"),
    ("*", re.compile(r"(x = g\[list\(_AXES\[:dim\]\)\]|r = g\[\"r\"\]|on_floor = g\[\"on_floor\"\]|"
                     r"return df\[cols\])\.to_numpy\(dtype=None\)"),
     "check_grains/check_contacts already made these columns float64 (on_floor bool)"),
    ("x_wall_forces_from_rows", re.compile(r"GranetWarning, stacklevel=4\)$"),
     "stacklevel 4 for 3: mutmut's trampoline frame makes both name a frame outside granet"),
    ("x_wall_forces_from_rows", re.compile(r"ax = np\.array\(\[_WALL_NORMALS\[v\]\[0\] for v in names\], (None)?\)|"
                                           r"cw\[\"f[nt]\"\]\.to_numpy\(None\)"),
     "axis numbers are ints (an int64 array anyway); check_contacts made fn and ft float64"),
    # analysis._chains
    ("*", re.compile(r"np\.full\(.+, -1, (None)?\)"),
     "np.full with the int fill value -1 makes an int64 array without the dtype"),
    ("*", re.compile(r"cosang = np\.clip\(.*, (None|-2), (1|2|None)\)$|cosang = np\.clip\(.*, -1, (2|None)\)$"),
     "the clip guards rounding only: |v . down| <= |v| |down| = |v|, and with axis-aligned gravity "
     "the rounded quotient cannot leave [-1, 1] either (the numerator is one of the rounded norm's terms)"),
    ("*", re.compile(r"(best|succ|pred|gid) = np\.full\(n, -2, np\.int64\)"),
     "a missing pointer: every use tests >= 0 or < 0, so -2 reads as -1"),
    ("x__edge_threshold", re.compile(r"return np\.zeros\(1\)"),
     "only for no edges: f > zeros(1) broadcasts to the same empty mask"),
    ("x_force_chains", re.compile(r"(size = np\.bincount\(gid\[in_chain\], \)|"
                                  r"fsum = np\.bincount\(gid\[src\[link\]\], weights=f\[link\], \)|"
                                  r"df\[\"length\"\] = np\.bincount\(gid\[src\[link\]\], weights=step, \)|"
                                  r"vec\[:, a\] = np\.bincount\(gid\[src\[link\]\], weights=dv\[:, a\], \)|"
                                  r"df\[\"layers\"\] = np\.bincount\(key // max\(int\(lay\.max\(initial=-1\)\) \+ 2, 1\), \)"
                                  r"\.astype\(float\))$"),
     "every chain 0..nc-1 has members and at least one link sent by one of them: the counts have length nc"),
    ("x_force_chains", re.compile(r"lay\.max\(initial=(None|-2)\)|max\(int\(lay\.max\(initial=-1\)\) \+ 2, 2\)"),
     "layers are >= -1 and a layering has grains: the (chain, layer) code base lay.max() + 2 is unchanged "
     "(it differs only for an empty layer array or one with every grain unreached, which has no chain)"),
    ("x_force_chains", re.compile(r"new = np\.full\(max\(nc, 2\), -1, np\.int64\)"),
     "new is read only at the ids of chains, which are < nc"),
    ("x_chain_statistics", re.compile(r"\"chain_grain_fraction\": .* if \(n\) or True else np\.nan"),
     "with no grain the mean of the empty map is NaN too (with a warning)"),
    ("x_chain_statistics", re.compile(r"\"load_fraction\": .* if f\.sum\(\) >= 0 else np\.nan"),
     "f.sum() = 0 gives 0/0 = NaN too (with a warning)"),
    ("x_chain_statistics", re.compile(r"np\.bincount\((dst|src)\[strong\], \) >= 2"),
     "minlength only pads zero counts, which never reach 2"),
    ("x_chain_statistics", re.compile(r"if \((lengths|f)\.size\) or True else np\.nan"),
     "the mean of an empty array is NaN too (with a warning)"),
    ("x_chain_statistics", re.compile(r"if \(f\.sum\(\) > 0\) or True else np\.nan"),
     "forces are >= 0, so f.sum() <= 0 means all are 0 and 0/0 is NaN too (with a warning)"),
    ("x_chain_statistics", re.compile(r"xi = .* if lengths\.size and mean >= 1 else|xi = .* if lengths\.size or mean > 1 else|"
                                      r"xi = .* if \(lengths\.size and mean > 1\) or True else"),
     "chain lengths are >= 1, so mean <= 1 means mean == 1, where -1/log(0) = 0.0 is the else value; "
     "an empty mean is NaN, and so is -1/log(1 - 1/NaN)"),
    ("x_strong_fraction_by_depth", re.compile(r"k = np\.clip\(np\.searchsorted\(edges, d, side=\"right\"\) - 1, "
                                              r"(None, int\(bins\) - 1|0, None|0, int\(bins\) \+ 1)\)"),
     "only the k of senders with a depth (d >= lo) are used, and those lie in [0, bins - 1] "
     "(edges[-1] = hi + 1 > d exactly)"),
    ("x_peters_chains", re.compile(r"connected_components\(A, (directed=(None|True))?\)"),
     "directed graphs use weak connectivity by default: the components of the undirected graph"),
    ("x_peters_chains", re.compile(r"(size|kept) = .*np\.bincount\(comp(\[big\])?, \)"),
     "minlength only pads zero counts: the labels used are those present"),
    ("x_peters_chains", re.compile(r"rank = np\.full\(n, (-1, None|-1, |np\.int64|\+1, np\.int64|-2, np\.int64)\)"),
     "rank is read only at the kept components, which are all overwritten (an object or int array alike)"),
    ("x_peters_chains", re.compile(r"df\.attrs\[\"chains\"\] = int\(labels\.max\(\) \+ 1\) if \(big\.any\(\)\) or True else 0"),
     "with no chain every label is -1, and -1 + 1 = 0"),
    ("x_peters_chains", re.compile(r"u = bvec / np\.where\(dist (>= 0|> 0), dist, (1|2|None)\)\[:, None\]"),
     "differs only at coincident centres, where bvec = 0: u is 0, NaN (neither passes |u . d| >= "
     "cos(angle) > 0) or, with None, a TypeError for such a degenerate contact"),
]

# -- weights (granet/weights/_propagate.py, _plan.py, _loads.py) ------------------------------------------
#: The push sweep and the relabelled sweep do the same additions in the same order, and the block
#: sweep on singleton sets does what the relabelled one does: their weights are bit-identical
#: (tests/weights/test_plan.py checks it), so which one runs is a matter of speed only.
SWEEP_CHOICE = ("only chooses which sweep runs (push, relabelled or blocks), whose weights are "
                "bit-identical; speed only")
EQUIVALENT += [
    ("xǁPlanǁ__init__", re.compile(r"^(at = np\.linspace\(|self\.local = |self\._swept = None$)"), SWEEP_CHOICE),
    ("xǁPlanǁsweep", re.compile(r"^self\._swept = (None|False)$"), SWEEP_CHOICE),
    ("xǁPlanǁ__init__", re.compile(r"^self\._first = None if (\(self\.local or self\.q is None\) and False|"
                                   r"self\.local and self\.q is None) else first$"),
     "the weights of the first sweep done inside Kahn's sort (set only for a linear rule) are bit for "
     "bit those of the plan's own sweeps (tests/transmissions/test_csr.py): taking or discarding "
     "them is speed only"),
    ("xǁPlanǁ__init__", re.compile(r'^first = getattr\(T, "_first", \)$'),
     "every Transmission sets _first (None when its sort did no sweep)"),
    ("xǁPlanǁ__init__", re.compile(r'^T\._first = ""$'),
     "T's plan is built once (cached in T._plan; the clones that drop the plan drop _first too): "
     "T._first is not read again, and None only frees the weights"),
    ("x_relabel", re.compile(r"^def x_relabel\(order, indptr, dst, q, scattered=True, ranks=True\):$|"
                             r"^_relabel\(order, indptr, dst, q, None, ranks, \*out\)$"),
     "scattered only adds prefetch hints (llvm.prefetch changes no value)"),
    ("xǁPlanǁsweep", re.compile(r"^self\._ranked = relabel\(self\.order, self\.indptr, self\.dst, self\.q, "
                                r"(None|self\.local|), ranks\)$"),
     "the fifth argument only adds or drops prefetch hints (llvm.prefetch changes no value)"),
    ("x_relabel", re.compile(r"^out = \(empty\(n if ranks else 0, (None)?\), empty\(n \+ 1, np\.int64\)"),
     "the rank work array as float64: ranks below 2^53 exactly, cast on the int64 stores"),
    ("x_relabel", re.compile(r"^out = \(empty\(n if (\(ranks\) or True|ranks) else (0|1), np\.int64\), "),
     "the rank work array's size without ranks: it is not read then (any size, n included, is spare)"),
    ("x_relabel", re.compile(r"^empty\(m, (None)?\)\)$"),
     "granet._jit.empty's default dtype is float64, the dtype the mutant removes"),
    ("x_sweep_ranked", re.compile(r"empty\(n\) if \(out is None\) or True else out\)$"),
     "a new result array instead of the caller's spare copy: the same values (speed only)"),
    ("xǁPlanǁsweep", re.compile(r"^return sweep_(push|ranked)\(.*(work=None|out=None|, )\)$"),
     "the sweep copies b instead of overwriting the caller's spare copy: the same additions "
     "(tests/weights/test_plan.py::test_sweeps_overwrite_only_their_own_copies), speed only"),
    ("x__topological", re.compile(r"^return plan_for\(T\)\.sweep\(b, (None)?\), None, None$"),
     "without the spare copy the sweep copies b itself: the same weights, speed only"),
    ("x_propagate", re.compile(r"^sweeps = (None|method == \"topological\" or not T\.nonlinear|"
                               r"method != \"topological\" and not T\.nonlinear|"
                               r"method == \"topological\" and T\.nonlinear)$|"
                               r"^elif sweeps (or load is None|and load is not None):$|"
                               r"^work = None  # new, and kept nowhere else$|"
                               r"^w, q, stuck = _topological\(T, b, (None)?\)$"),
     "whether propagate makes the sweep a spare copy of w0 (or hands it w0 + load): a copy more "
     "or less, never the same array as the result's w0 or load (test_sweeps_overwrite_only_their_"
     "own_copies), speed only"),
    ("xǁPlanǁ__init__", re.compile(r"^self\.blocks = None if start is None or start\.size - \d+ == "
                                   r"T\.n_grains else np\.asarray\(start\)$"), SWEEP_CHOICE),
    ("xǁPlanǁ__init__", re.compile(r"^self\.floor_idx = (None|np\.flatnonzero\(share >= 0\))$"),
     "grains off the floor have floor share 0: including them adds w·0 to the floor (at most the "
     "sign of a zero changes, for a negative weight on an abstract network)"),
    ("xǁLevelPlanǁ__init__", re.compile(r"^depth = int\(level\.max\(\)\) \+ (2 if n else 0|1 if n else 1)$"),
     "an extra level holds no grain and no edge: the level sweep passes over it"),
    ("x__topological", re.compile(r"^stuck = np\.zeros\(T\.n_grains, (dtype=None)?\)$"),
     "stuck is only read by flatnonzero: a float array of 0/1 marks the same grains"),
    ("x__topological", re.compile(r"^break$"),
     "a level without out-edges is the last one (a grain of level k + 1 has a sender at level k)"),
    ("x_by_layers", re.compile(r'^warnings\.simplefilter\("ignore", \)$'),
     "granet.layers warns only with GranetWarning (a degenerate layering)"),
    ("x_by_layers", re.compile(r"^key = np\.where\(lay < 0, lay\.max\(\) \+ \d+, lay\)"),
     "any key past the last layer puts the unreached grains in the last block; the empty blocks "
     "in between solve and push nothing"),
    ("x_by_layers", re.compile(r"^bounds = np\.searchsorted\(key\[order\], np\.arange\(int\(key\.max\(\)\) \+ \d+\)\)$"),
     "bounds past the last key are empty blocks, which solve and push nothing"),
    ("x_by_layers", re.compile(r"^C = Neighbours\(T\.n_grains, np\.column_stack\(\[T\.senders, T\.supporters\]\), "
                                r"(packing=None)?\)$"),
     "C's packing only names grains in C's messages (layers reads T.packing); and any "
     "layering of T gives the same weights"),
    ("x_strip_load", re.compile(r"^step = max\(\d+, _CHUNK // max\(pk\.n, \d+\)\)"),
     "the chunk size of the line search: any chunking gives the same loads (tested with chunks "
     "of 1 and 5 points)"),
    # warnings.warn(..., stacklevel=3) from a helper of propagate: mutmut's trampolines add frames,
    # so under mutmut no test can see the stack level; tests/weights/test_propagate_values.py
    # checks it (the warning names the caller's file) in the plain test run
    ("*", re.compile(r"GranetWarning, (stacklevel=4)?\)$"), "stack level: checked outside mutmut only"),
]

# the contact graph (granet/network/_graph.py, _contacts.py)
_FAST_PATH = ("the already-canonical fast path is only a shortcut: a stricter test falls back to the "
              "sort, which gives the same pairs")
EQUIVALENT += [
    ("x_warn_overlaps", re.compile(r"^def x_warn_overlaps\(pk, i, j, dist, stacklevel=4\):$"),
     "stack level: checked outside mutmut only"),
    ("x_contacts", re.compile(r"^return Contacts\(n, np\.zeros\(\(0, [23]\), ?(dtype=(np\.int64|None))?\), packing=pk\)$"),
     "an empty pair array is reshaped to (0, 2) int64 by the canonical-pairs check"),
    ("x_contacts", re.compile(r"^cut = (3\.0 \* float\(r\.max\(\)\) \* \(1\.0 \+ tol / 2\.0\)|2\.0 \* float\(r\.max\(\)\) "
                              r"\* \(2\.0 \+ tol / 2\.0\)|2\.0 \* float\(r\.max\(\)\) \* \(1\.0 \+ tol \* 2\.0\)) \+ atol$"),
     "a longer KD-tree reach only adds candidates that the exact distance test drops; its use in the "
     "narrow-box check is tested at the boundary"),
    ("x__canonical_pairs", re.compile(r'^raise InputError\(f"\{name\} row \{k\} joins grain \{p\[k, 1\]\} to itself"\)$'),
     "a self-loop has p[k, 0] == p[k, 1]"),
    ("x__canonical_pairs", re.compile(r"^if key\.size == (0 and|1 or) \(np\.all\(p\[:, 0\] < p\[:, 1\]\) and "
                                      r"np\.all\(key\[1:\] > key\[:-1\]\)\):$"), _FAST_PATH),
    ("x__canonical_pairs", re.compile(r"^if key\.size == 0 or \(np\.all\((None|p\[:, 1\] < p\[:, 1\]|p\[:, 0\] <= p\[:, 1\])\) "
                                      r"and np\.all\(key\[1:\] > key\[:-1\]\)\):$"),
     _FAST_PATH + " (self-loops are refused before, so <= is <)"),
    ("x__canonical_pairs", re.compile(r"^if key\.size == 0 or \(np\.all\(p\[:, 0\] < p\[:, 1\]\) and np\.all\(None\)\):$"),
     _FAST_PATH),
    ("x__canonical_pairs", re.compile(r"^key = lo \* np\.int64\(n\) - hi$"),
     "keys lo·n − hi increase only where lo increases and hi decreases; with p[:, 0] < p[:, 1] the "
     "fast path then takes unsorted input only if it is sorted by lo with hi falling, e.g. (0, 2), "
     "(0, 1) — tested; otherwise the sort runs"),
    ("x_missing_pairs", re.compile(r"^n = max\(big\.n_grains, small\.n_grains, (2)?\)$"),
     "the key base changes only when both graphs have at most one grain, hence no pairs"),
    ("x__frame", re.compile(r"^out = pd\.DataFrame\(cols, index=like\.index, (copy=(None|True))?\)$"),
     "copying or not copying the columns changes memory, not one value (pandas copy-on-write)"),
    ("x__tree", re.compile(r"^per = None$"),
     "box[:-1] then takes the infinite lengths of the open axes too, which scipy's cKDTree treats "
     "as open (checked: same pairs)"),
    ("xǁGrainGraphǁ__init__", re.compile(r"^a\[flipped\] /= -1$"), "x / −1 is −x exactly in IEEE arithmetic"),
    ("*", re.compile(r"\.reshape\(-2, 2\)"), "numpy reads any negative size as 'unknown', like -1"),
    ("xǁGrainGraphǁfrom_igraph", re.compile(r"^pairs = np\.array\(graph\.get_edgelist\(\), (dtype=None)?\)\.reshape\(-1, 2\)$"),
     "igraph's edge list holds Python ints: numpy makes int64 without the dtype"),
    ("xǁGrainGraphǁfrom_networkx", re.compile(r"^pairs = np\.array\(\[\(u, v\) for u, v, _ in edges\], (dtype=None)?\)\.reshape\(-1, 2\)$"),
     "the nodes are checked to be the ints 0 … N-1: numpy makes int64 without the dtype"),
    ("xǁGrainGraphǁto_igraph", re.compile(r"^g = ig\.Graph\(n=self\._n, edges=self\._pairs\.tolist\(\), (directed=None)?\)$"),
     "directed=None and the default are both an undirected graph"),
]

# orienting and the rules, the condensation, ids_local (granet/transmissions/_build.py, _rules.py,
# _order.py, _csr.py)
#: balance_fractions solves every grain at once (np.linalg.solve for D supports, pinv for more)
#: and sends the grains whose forces are not non-negative and exact to _nonneg_balance, which
#: takes the same forces whenever they exist (the unique balance for D independent supports, the
#: non-negative least-norm one for more; tests/transmissions/test_build_values.py checks it
#: against an enumeration of support sets)
_BALANCE_FALLBACK = ("only sends more grains to the per-grain fallback, which takes the same (unique or "
                     "non-negative least-norm) forces up to rounding: speed, not the balance")
EQUIVALENT += [
    ("x_transmission", re.compile(r'^rule_fn = ""$'),
     "rule_fn is read only by non-linear propagation, and a non-linear rule sets it"),
    ("x__force_transmission", re.compile(r'^(report=None, )?strict=strict, cycles="condense",$'),
     "Transmission makes the same empty TransmissionReport when none is given"),
    ("x_ids_local", re.compile(r"^if m == 0 or n (<= 2|< 3):$"),
     "with n = 2 every gap |src - dst| is at most 1 <= 64: local either way"),
    ("x_condensation", re.compile(r"^g = sp\.csr_matrix\(\(np\.ones\(indices\.size, (None)?\), indices, indptr\), "
                                  r"shape=\(n, n\)\)$"),
     "connected_components reads only the sparsity pattern: ones of any dtype give the same sets"),
    ("x_condensation", re.compile(r'^ncomp, lab = connected_components\(g, connection="strong"\)$'),
     "directed=True is scipy's default"),
    ("x_condensation", re.compile(r"^src = np\.repeat\(np\.arange\(n, (dtype=None)?\), np\.diff\(indptr\)\)$"),
     "src only indexes lab: any integer dtype gives the same labels"),
    ("x_find_cycle", re.compile(r"^pred = np\.full\(n, (\+1, )?np\.int64\)$"),
     "pred is read only at remaining grains, and each grain Kahn's sort leaves has a remaining "
     "predecessor: the fill value is never read"),
    ("x_normalise_rows", re.compile(r"^tot = np\.bincount\(src, weights=values, \)$"),
     "only tot[src] is read, and bincount's length max(src) + 1 covers every src"),
    ("x_uniform_fractions", re.compile(r"^s = np\.bincount\(src, \)$"),
     "only s[src] is read, and bincount's length max(src) + 1 covers every src"),
    ("x_balance_fractions", re.compile(r"^det_ok = np\.abs\(np\.linalg\.det\(U\)\) (>= 1e-12|> 1\.000000000001)$"),
     _BALANCE_FALLBACK),
    ("x_balance_fractions", re.compile(r"^f\[det_ok\] = None$"), _BALANCE_FALLBACK),
    ("x_balance_fractions", re.compile(r'^resid = np\.linalg\.norm\(np\.einsum\("mdk,mk->md", U, np\.nan_to_num\(f\)\) '
                                       r"- g, (axis=None)?\)$|np\.nan_to_num\(f\)\) \+ g, axis=1\)$"), _BALANCE_FALLBACK),
    ("x_balance_fractions", re.compile(r"^good = np\.all\(f (> -1e-12|>= \+1e-12|>= -1e-12), (axis=(1|None))?\) & "
                                       r"\(resid (<|<=) 1e-9\)$"), _BALANCE_FALLBACK),
    ("x_balance_fractions", re.compile(r"^f = np\.where\(good\[:, None\], np\.clip\(np\.nan_to_num\(f\), 0, None\), "
                                       r"(None|1\.0)\)$"),
     "the rows of the grains that are not good are all overwritten by the fallback's forces"),
    ("x_balance_fractions", re.compile(r"^f = np\.where\(good\[:, None\], np\.clip\(np\.nan_to_num\(f\), None, None\), 0\.0\)$"),
     "good forces are >= -1e-12: unclipped, they change a fraction by at most ~1e-12 (the "
     "fractions are clipped at 0 after)"),
    ("*", re.compile(r"^if r >= 1e-9:$"),
     "the tolerance's own boundary: no input gives an NNLS residual of exactly 1e-9"),
    ("x__nonneg_balance", re.compile(r"^rhs\[-1\] = 2\.0$"),
     "the least-distance NNLS is linear in its right-hand side: u and res scale by 2, "
     "z = -res[:-1] / res[-1] does not"),
    ("x__nonneg_balance", re.compile(r"^if res\[-1\] (<= -1e-12|< \+1e-12):"),
     "the guard against dividing by res[-1] ~ 0 (an infeasible least-distance problem); forces "
     "from such a division fail the residual check that follows"),
    ("x__nonneg_balance", re.compile(r"^if np\.linalg\.norm\(U @ fl - g\) (< 1e-10|<= 1\.0000000001):$"),
     "the least-distance forces balance whenever res[-1] < 0 (a feasible problem, solved exactly); "
     "the check guards rounding only"),
]

# the CSR kernels' Python callers (_csr.py, _order.py): what they allocate for the kernels and
# which of two exact paths runs. Outputs' shapes and dtypes are tested exactly
# (test_the_csr_kernels_return_arrays_of_exact_shape_and_dtype) and NUMBA_BOUNDSCHECK=1 under
# mutmut catches a scratch array allocated too small; what is left are the scratch arrays' dtypes
# and spare sizes, and choices between paths that give the same arrays
_SCRATCH_INT = ("a counter or (in-degree, level) scratch array as float64 instead of int32/int64: every "
                "value is an integer below 2^53, stored and compared exactly (the kernels cast on the "
                "integer stores); the narrow type is for memory traffic only")
_SPARE = "a larger (or a one-slot instead of an empty) scratch array: the spare slots are never read"
_HUGE = ("differs only from 2^31 grains or edges on (where int32 counters or records could "
         "overflow), a size no machine here holds (> 100 GB of arrays)")
_COMPILED_CHECK = ("only chooses between valid_edges' compiled check and the numpy checks, which accept "
                   "and refuse the same arrays with the same messages (tests/transmissions/test_csr.py "
                   "runs both): speed only")
_RECORDS = ("only chooses Kahn's 16-byte int32 records or the 24-byte int64 ones, which give the same "
            "levels, order and weights (test_csr.py runs both, wide=True): memory traffic only")
EQUIVALENT += [
    ("*", re.compile(r"empty\(m if (copy and )?has_q else 0, (None)?\)|^w = empty\(n if sweep else 0, (None)?\)$"),
     "granet._jit.empty's default dtype is float64, the dtype the mutant removes"),
    ("*", re.compile(r"^has_q = len\((q|sq)\) == m and m >= 0$"),
     "with m = 0 there are no edges: has_q only decides whether an empty fraction array is filled"),
    ("x_sender_csr", re.compile(r"^counts = \(np\.zeros\(\(n >> s\) \+ 2, (None)?\), np\.zeros\(n, np\.int32\)\)$"),
     _SCRATCH_INT),
    ("x_kahn_levels", re.compile(r"^indeg = np\.zeros\(n, (None)?\)  # as sender_csr's"), _SCRATCH_INT),
    ("x_kahn_levels", re.compile(r"^counted = None$"),
     "the in-degrees handed in are replaced by zeros and counted again: the same counts"),
    ("x_sender_csr", re.compile(r"^counts = \(np\.zeros\(\(n (<<|>>) s\) \+ (2|3), np\.int32\), np\.zeros\(n, np\.int32\)\)$|"
                                r"empty\((2 \* m if \(buckets\) or True else 0|3 \* m if buckets else 0|"
                                r"2 \* m if buckets else 1), np\.int64\)\)$|"
                                r"^work = counts \+ \(empty\(n if (\(not buckets\) or True|not buckets) else (0|1), np\.int64\), "),
     _SPARE),
    ("x_valid_edges", re.compile(r"^counts = \(np\.zeros\(\(n >> shift\) \+ 2 if (\(count\) or True else 0|count else 1), "
                                 r"np\.int32\), np\.zeros\(n if count else 0, np\.int32\)\)$|"
                                 r"^counts = \(np\.zeros\(\(n >> shift\) \+ 2 if count else 0, np\.int32\), "
                                 r"np\.zeros\(n if (\(count\) or True else 0|count else 1), np\.int32\)\)$"), _SPARE),
    ("x_sender_csr", re.compile(r"^counted = None$"),
     "the counters handed in are ignored and counted again: the same counts"),
    ("xǁTransmissionReportǁ__getattr__", re.compile(r'^make = self\.__dict__\.get\("_make", (None)?\)\.pop\(name, None\)$'),
     "_make is missing only while an instance is being restored without __init__ (unpickling, "
     "copy), when the names looked up are dunders: AttributeError either way"),
    ("xǁTransmissionǁ__init__", re.compile(r"^(counts=None, senders=False|counts=counts, senders=(None|True)|"
                                            r"senders=False|counts=counts), direct=local\)$"),
     "sender_csr counting again (counts=None or left out: the same counters) or making the senders "
     "the caller drops: the same CSR, speed and memory only"),
    ("xǁTransmissionǁ__init__", re.compile(r"^if local (or counts is None|and counts is not None):$"),
     "only chooses between the permutation sort and sender_csr, which give the same canonical CSR "
     "(both stable by sender, then supporter) and name a repeated edge alike (test_csr.py runs both "
     "orders of ids on both sizes): speed only"),
    ("xǁTransmissionǁ_kahn", re.compile(r"^lev, done, order = kahn_levels\(self\._n, np\.asarray\(self\._indptr\), "
                                         r"np\.asarray\(self\._dst\), (None)?\)$"),
     "Kahn's sort counting the in-degrees again instead of taking sender_csr's: the same counts"),
    ("x_edge_arrays", re.compile(r"or src\.size < max\(at_least, 2\) or src\.size >= 2\*\*31\):$|"
                                 r"or src\.size < max\(at_least, 1\) or src\.size >= 2 \* 31\):$"), _COMPILED_CHECK),
    ("x_edge_arrays", re.compile(r"or src\.size < max\(at_least, 1\) or src\.size (> 2\*\*31|>= 3\*\*31|>= 2\*\*32)\):$"),
     _HUGE),
    ("x_edge_arrays", re.compile(r"\.astype\(np\.int64, copy=None\)"),
     "astype's copy=None, like copy=False, copies only when the dtype changes"),
    ("x_kahn_rows", re.compile(r"^def x_kahn_rows\(ptr, sd, sq, indeg, b=None, wide=True\):$|"
                               r"^small = (None|n < 2\*\*31 or not wide|n < 2 \* 31 and not wide|n < 2\*\*31 and wide)$"),
     _RECORDS),
    ("x_kahn_rows", re.compile(r"^small = n (<= 2\*\*31|< 3\*\*31|< 2\*\*32) and not wide$"), _HUGE),
    ("x_kahn_rows", re.compile(r"^r = 3$"),
     "without the sweep each record needs two integers (in-degree, level): a stride of 3 leaves one "
     "unused"),
    ("x_kahn_rows", re.compile(r"^sw = st\.view\(np\.float64\) if \(sweep\) or True else w$"),
     "without the sweep the kernel never touches sw"),
    ("x_kahn_rows", re.compile(r"^sw = st\.view\(None\) if sweep else w$"),
     "ndarray.view(None) is a float64 view, like view(np.float64)"),
]

# the transmission (granet/transmissions/_transmission.py)
EQUIVALENT += [
    ("xǁTransmissionǁ__init__", re.compile(
        r"^fast = (None|None if \(fractions is None and not nonlinear\) or True else edge_arrays\(senders, supporters, fractions\)|"
        r"None if fractions is None or not nonlinear else edge_arrays\(senders, supporters, fractions\)|"
        r"None if fractions is None and not nonlinear else edge_arrays\((None, supporters|senders, None), fractions\))$"),
     "only sends the edges to the numpy checks instead of the compiled one (edge_arrays declines "
     "None): the same arrays accepted or refused with the same messages (test_csr.py runs both)"),
    ("xǁTransmissionǁ__init__", re.compile(r'^counts = ""$'), "overwritten on every path before it is read"),
    ("xǁTransmissionǁ__init__", re.compile(r"^local = (None|ids_local\(n, fast\[1\], fast\[1\]\))$"),
     "only chooses the canonical sort (plain or the scattered CSR), which give the same CSR: speed only"),
    ("xǁTransmissionǁ__init__", re.compile(r"^counts = valid_edges\(n, \*fast, \)$|"
                                           r"^counts = None( if \(local\) (and False|or True) else counts)?$|"
                                           r"^counts=(counts|None), (senders=(None|True|False))?\)$|^senders=False\)$"),
     "the counters of the compiled check are handed to sender_csr, which counts them itself when "
     "given none; writing the senders array (unread) changes nothing: the same CSR"),
    ("xǁTransmissionǁ__init__", re.compile(r'^j = int\(np\.searchsorted\(indptr, dup, \)\) - 1'),
     "dup is the later of two equal edges of one sorted row, never the row's first: indptr[j] < dup "
     "< indptr[j + 1], where side 'left' and 'right' find the same row"),
    ("xǁTransmissionǁ__init__", re.compile(r"^self\._supports = None"),
     "the supports property makes np.diff(indptr) when missing: the same counts"),
    ("xǁTransmissionǁ_kahn", re.compile(r'^w = ""$'), "read only with the sweep, which the local path never does"),
    ("xǁTransmissionǁ_kahn", re.compile(r"^np\.asarray\(self\._w0\) if \(sweep\) or True else None\)$"),
     "kahn_rows sweeps only with fractions (a linear rule): without them its b is ignored"),
    ("*", re.compile(r"^if dup (> 0|>= 1):$"),
     "a repeated edge is found as the later of two equal edges of a stable sort: its position "
     "(or edge index, the first of its row) is never 0"),
    ("x__ranges", re.compile(r"^return np\.arange\(int\(sizes\.sum\(\)\), (dtype=None)?\) - off$"),
     "np.arange of a Python int is int64 already"),
    ("xǁTransmissionǁ__init__", re.compile(r"^self\._indeg = None\b"),
     "the in-degrees handed to the first topological sort are recounted by it when missing "
     "(the same counts; tested through a copy made before the sort)"),
    ("xǁTransmissionǁ__init__", re.compile(r'^self\._topo = ""$'),
     "_topo is read only through topological_order, which computes the levels (and _topo) first"),
    ("xǁTransmissionǁ_kahn", re.compile(r"^remaining\[order\[:done\]\] = None$"),
     "numpy stores None as False in a bool array"),
    ("xǁTransmissionǁ_kahn", re.compile(r'^rptr = rd = rq = ""$'),
     "the plain path never copies rows, so these are not kept (copy is False)"),
    ("xǁTransmissionǁ_condense", re.compile(r"^out = np\.zeros\(start\.size \+ 1\)$"),
     "one slot more than sets: only out[big] is read"),
    ("xǁTransmissionǁfrom_igraph", re.compile(r"^e = np\.array\(graph\.get_edgelist\(\), (dtype=None)?\)\.reshape\(-1, 2\)$"),
     "igraph's edge list holds Python ints (int64 without the dtype); an empty one becomes "
     "int64 indices in the constructor"),
]

# the navigation map (granet/network/_navigation.py, _nav_*.py)
_PREFILTER = ("the shortcut that drops simplices without an original row is only a prefilter: the "
              "per-edge test (ra < n) | (rb < n) drops the same edges after it")
_REGION = ("the region certified without a query only decides which spheres skip the exact KD-tree "
           "test: a larger slack sends more spheres to the query (same result)")
EQUIVALENT += [
    ("x_ghost_corners", re.compile(r"^corners = np\.array\(np\.meshgrid\(\*\[\[0, 1\]\] \* d, \)\)\.reshape\(d, -1\)\.T$"),
     "meshgrid's xy indexing lists the same 2^D corners in another order; the ghosts' order "
     "does not change the triangulation's real edges"),
    ("x_ghost_corners", re.compile(r"\.reshape\(d, -2\)\.T$"),
     "numpy reads any negative size as 'unknown', like -1"),
    ("x__model_check", re.compile(r"^slack = (3\.0 \* shift \+ 1e-9 \* |2\.0 \* shift \+ 1e-9 / )"
                                  r"float\(np\.max\(pk\.box\[np\.isfinite\(pk\.box\)\]\)\)$"), _REGION),
    ("x__model_check", re.compile(r"^slack = 2\.0 \* shift - 1e-9 \* float\(np\.max\(pk\.box\[np\.isfinite\(pk\.box\)\]\)\)$"),
     "the slack must exceed the mirror jitter (shift = 1e-4 r_min) plus the period's rounding: "
     "2 shift - 1e-9 L still does for any box narrower than 1e5 smallest radii (not strictly "
     "equivalent: a wider box, which no packing here has, could tell)"),
    ("x_cross_edges", re.compile(r"^if originals_only and m (!= point_row\[-1\] \+ 1|== point_row\[-1\] - 1|"
                                 r"== point_row\[\+1\] \+ 1|== point_row\[-2\] \+ 1|== point_row\[-1\] \+ 2):"),
     _PREFILTER),
    ("x_cross_edges", re.compile(r"^t = t\[\(simplices <= n_grains\)\.any\(axis=1\)\]"), _PREFILTER),
    ("x_row_order", re.compile(r"^if rows\.shape\[0\] (!= 0|== 1) or bound \*\* k >= 2\*\*62:$|"
                               r"^if rows\.shape\[1\] == 0 or bound \*\* k >= 2\*\*62:$|"
                               r"^if rows\.shape\[0\] == 0 or bound \*\* k (> 2\*\*62|>= 2 \* 62|>= 2\*\*63):$"),
     "the int64 key and np.lexsort give the same stable permutation whenever the key fits "
     "(bound**k <= 2**63): these only move inputs between the two paths"),
    ("x_delaunay_simplices", re.compile(r"^tri = _qhull\(lambda q, opt: Delaunay\(q, (qhull_options=None)?\), p, "
                                        r"\"Qbb Qc Qz Q12\"\)$|"
                                        r"^tri = _qhull\(lambda q, opt: Delaunay\(q, qhull_options=opt\), p, None\)$"),
     "scipy's Delaunay options default to exactly 'Qbb Qc Qz Q12' for D <= 4; the joggle ('QJ') retry "
     "is reached only when qhull fails on points with their ghost box corners, which are never "
     "degenerate (full-dimensional)"),
    ("x_tile_counts", re.compile(r"^periods = np\.asarray\(periods, dtype=None\)$"),
     "int periods: every use is a true division, which makes floats"),
    ("x_model_simplices", re.compile(r"^d, _ = tree\.query\(c, \)$"), "k=1 is cKDTree.query's default"),
    ("x_model_simplices", re.compile(r"^k = min\(17, tree\.n\)$"),
     "how many nearest points are tested first: the ball query tests every point beyond them "
     "that can be inside (exact either way)"),
    ("x_model_simplices", re.compile(r"^unsure = np\.flatnonzero\((empty & \(d\[:, -1\] \*\* 2 - wmax < q2 - tol\) \| \(k < tree\.n\)|"
                                     r"empty \| \(d\[:, -1\] \*\* 2 - wmax < q2 - tol\) & \(k < tree\.n\)|"
                                     r"empty & \(d\[:, (\+1|-2)\] \*\* 2 - wmax < q2 - tol\) & \(k < tree\.n\)|"
                                     r"empty & \(d\[:, -1\] \*\* 2 - wmax <= q2 - tol\) & \(k < tree\.n\))\)$"),
     "these only send more spheres (a nearer neighbour's bound, <=, every sphere) to the exact "
     "ball query, which gives the same verdict (a non-empty sphere stays non-empty)"),
    ("x_model_simplices", re.compile(r"^unsure = np\.flatnonzero\(empty & \(d\[:, -1\] \*\* 2 - wmax < q2 \+ tol\) & \(k < tree\.n\)\)$|"
                                     r"^unsure = np\.flatnonzero\(empty & \(d\[:, -1\] \*\* 2 - wmax < q2 - tol\) & \(k <= tree\.n\)\)$|"
                                     r"^near = tree\.query_ball_point\(c\[t\], np\.sqrt\(max\(q2\[t\] \+ wmax, 1\.0\)\)\)$"),
     "more spheres re-checked, or a larger ball: the exact re-check tests a superset of the "
     "points that can be inside (same verdict)"),
    ("x_model_points", re.compile(r"^x = np\.array\(x, (dtype=None)?\)$"),
     "the callers pass float centres (Packing's): np.array copies them as float64 anyway"),
    ("x__qhull", re.compile(r'^return build\((None, "QJ"|q, None|"QJ"|q, )\)$'),
     "the joggle retry runs only when qhull fails on the points with their ghost box corners, "
     "which are full-dimensional: no input reaches it",
     re.compile(r'^return build\(q, "QJ"\)$')),
    ("x__frame", re.compile(r"^return c, float\(np\.abs\(points \+ c\)\.max\(\)\) or 1\.0$|"
                            r"^return c, float\(np\.abs\(points - c\)\.max\(\)\) or 2\.0$"),
     "another positive scale for the centred points (one rounding per coordinate, mapped back by "
     "the same scale), or the fallback for points all at one place, which are 0 either way "
     "(the centring itself is tested: test_point_tessellations_do_not_depend_on_where_the_packing_lies)"),
    ("x_unique_keys", re.compile(r"^k = np\.sort\(np\.asarray\(k, dtype=np\.int64\), (kind=None)?\)$"),
     "integers sorted by any algorithm are the same array (stability only orders equal values)"),
    ("x_regular_simplices", re.compile(r"^hull = _qhull\(build, p, None\)$"),
     "the ghost retry's options: 'Qbb' only rescales the lifted coordinate and 'Qc' only records "
     "coplanar points, on ghost-padded, non-degenerate input (same facets)"),
    ("x_regular_simplices", re.compile(r"^rr = np\.asarray\(radii, dtype=None\) / scale$"),
     "the radii are numbers: the division by the float scale makes float64 either way"),
    ("x_regular_simplices", re.compile(r"^return ConvexHull\(np\.column_stack\(\[q, \(q \* q\)\.sum\(axis=1\) - w\]\), (qhull_options=None)?\)$"),
     "opt is None on the first attempt; on the ghost retry 'Qbb' only rescales the lifted coordinate "
     "and 'Qc' only records coplanar points, on ghost-padded, non-degenerate input (same facets)"),
    ("x__qhull", re.compile(r"^raise InputError\("), "the message of the joggle retry's failure, which no input reaches (above)"),
    ("x__qhull", re.compile(r"^return build\(q, None\)$"),
     "the ghost retry's options: Delaunay's defaults are the same 'Qbb Qc Qz Q12'; for the lifted "
     "hull 'Qbb' only rescales the lifted coordinate and 'Qc' only records coplanar points, on "
     "ghost-padded, non-degenerate input (same facets)",
     re.compile(r"^return build\(q, ghost_options\)$")),
    ("xǁShadowsǁ__init__", re.compile(r"^lo, cell, counts = np\.zeros\([23]\), np\.ones\([23]\), np\.ones\([23], np\.int64\)$"),
     "the kernels read only entries 0 and 1 of lo, cell and counts"),
    ("xǁShadowsǁ__init__", re.compile(r"^counts\[a\] = max\((2, int\(period\[a\] // side\)|1, int\(period\[a\] / side\))\)$|"
                                      r"^counts\[a\] = int\(\(\(xh\[:, a\] \+ r\)\.max\(\) - lo\[a\]\) (/ side\) \+ 1|// side\) \+ 2)$"),
     "the shadow grid is only an index: any number of periodic cells (period / count each), or "
     "open-axis cells that still cover the grains (x / side rounds to at least x // side), give "
     "the same answers"),
    ("x__missing", re.compile(r"^ka = (None|pairs\[:, 0\]\.astype\(np\.int64\) / n \+ pairs\[:, 1\]|"
                              r"pairs\[:, 1\]\.astype\(np\.int64\) \* n \+ pairs\[:, 1\])$|"
                              r"^kb = extra\[:, (0\]\.astype\(np\.int64\) / n|1\]\.astype\(np\.int64\) \* n) \+ extra\[:, 1\]$|"
                              r"^return extra\[~np\.isin\(kb, None\)\]$"),
     "these keys match no pair (or only the same pair): contacts already in C are appended again, "
     "and GrainGraph keeps the first row of a repeated pair (the tessellation's, same gap and "
     "face); the sign slips, which can drop a missing contact, are tested"),
    ("xǁShadowsǁ__init__", re.compile(r"^cell\[a\] = None$"),
     "a nan cell width along a periodic axis: numba's int(nan) is one fixed value, so every grain "
     "and point falls in one cell and the early stop never fires (nan comparisons): every grain "
     "is tested, the same answers (checked against the brute force in test_nav_surface)"),
    ("x_point_keys", re.compile(r"^keep = \(simplices >= x\.shape\[0\]\)\.any\(axis=None\) \| model_simplices\($"),
     "ghost corners are added only when qhull fails on the points (collinear or coplanar input), and "
     "then every simplex has a ghost vertex: the mask is all True either way; without ghosts the "
     "scalar is False, as is every row"),
    ("x__slab_keys", re.compile(r"^keep = np\.ones\(simplices\.shape\[0\], (dtype=None)?\)$"),
     "_pair_keys reads keep as a truth value: 1.0 is True"),
    ("x__slab_keys", re.compile(r"^elif \(simplices > x\.shape\[0\]\)\.any\(\):$"),
     "ghost corners come 2^D at once (rows n .. n + 2^D - 1) and enclose the degenerate points, so "
     "simplices on both sides of them use corners other than the first, row n: the tile is declined either way"),
    ("x__slab_keys", re.compile(r"^(first = x\[simplices, a\]\.min\(axis=None\)|"
                                r"mine (=|\|=) \(first >= h_lo\) & \(first < h_hi\)|"
                                r"mine &= \(first >= h_lo\) (\| \(first < h_hi\)|& \(first <= h_hi\)))$"),
     "the home filter only spares certifying a simplex in two tiles: without it (or with a tile's "
     "whole range, or the upper bound included) a simplex of an overlap is certified in both, exactly, "
     "and its keys come twice (near keys are made unique, a far key's witness twice is the same test); "
     "dropping one is tested (first > h_lo)"),
    ("x_slab_pair_keys", re.compile(r"^return _slab_keys\(x, rad, grain_r, owner, n_grains, limit, None\)$"),
     "(the first return) check is None there, or periods is None: an open packing, for which "
     "point_keys makes no check (the one-tile return's twin is killed)"),
    ("x_slab_pair_keys", re.compile(r"^if periods is None and check is None:$"),
     "point_keys passes periods and check together: both for a periodic packing, neither for an open one"),
    ("x_slab_pair_keys", re.compile(r"^at_least = workers if .*MIN_SLAB_ROWS.* else 1  # a tile per thread at least$|"
                                    r"^target = COMPILED_SLAB_ROWS if .* else SLAB_ROWS$"),
     "only how many tiles the band is cut in: each simplex is certified in its one home tile, the "
     "same keys in any tiling"),
    ("x_slab_pair_keys", re.compile(r"^counts = tile_counts\(n_rows, periods, margin, target, \)$|^if counts\.prod\(\) == 2:$"),
     "only the tiling: no tile per thread required, or one tile run through the tiled path (its home "
     "filter passes all) and two tiles as one: each simplex certified once, the same keys"),
    ("x_slab_pair_keys", re.compile(r"^rows, tile = np\.arange\(n_rows\), np\.zeros\(n_rows, (None)?\)$"),
     "float tile numbers are the same small integers exactly: the same stable order and bounds"),
    ("x_slab_pair_keys", re.compile(r"^rows, bounds = rows\[order\], np\.searchsorted\(tile\[order\], np\.arange\(counts\.prod\(\) \+ 2\)\)$"),
     "a spare bound after the last tile's: the loop reads bounds[flat] and bounds[flat + 1] only"),
    ("x_slab_pair_keys", re.compile(r"^if k >= 0:$"),
     "for tile 0: lo_k = max(lo, 0) = lo (the one-sided band's lo is slack > 0) and a home from 0, "
     "which every simplex has (the one-sided band has no row below 0)"),
    ("x_slab_pair_keys", re.compile(r"^(lo_k|hi_k)\[a\] = None$"), _REGION),
    ("x_slab_pair_keys", re.compile(r"^hi_k\[a\] = min\(hi\[a\], \(k (\+ 1\) \* width - margin|- 1\) \* width \+ margin)\)$"),
     "a smaller region of the tile: " + _REGION),
    ("x_slab_pair_keys", re.compile(r"^home_hi\[t\] = \(k \+ 2\) \* width$"),
     "a home reaching into the next tile only makes some simplices certified in both (exactly), "
     "the same keys (near ones unique, far ones repeated)"),
    ("x_slab_pair_keys", re.compile(r"^with ThreadPoolExecutor\(max_workers=None\) as pool:$"),
     "the pool's size only changes how many tiles run at once"),
    ("x_slab_pair_keys", re.compile(r"^if k (<= count - 1|< count \+ 1):$"),
     "for the last tile: hi_k = min(hi, L + m) = hi, and a home ending at L drops only simplices with "
     "every vertex in [L, L + m), translates by a period of ones in [0, m) that tile 0 certifies "
     "(the same grain pairs; their witness, a period away, is as much under the periodic packing)"),
    ("x_slab_pair_keys", re.compile(r"^periods=None, margin=1\.0, workers=None\):$"),
     "the only caller (point_keys) passes margin"),
    ("x_slab_pair_keys", re.compile(r"^workers = threads\(None\)$"),
     "the threads only set how many tiles the band is cut in (at least one per thread): each simplex "
     "is certified in its one home tile, the same keys in any tiling"),
    ("x_row_keys", re.compile(r"^return unique_keys\(key\), key\[:0\], real\[:[01]\], real\[:[01]\], real\[:[01]\]$"),
     "with an infinite limit there are no far keys, and every caller reads fa, fb and sel only for "
     "far keys (far.size == 0 skips the face points, and _inside_keys returns the near keys)"),
    ("x_point_keys", re.compile(r"^margin=margin, (workers=None)?\)$"),
     "the threads (default: every core) only set how many tiles the band is cut in, at least one "
     "per thread: each simplex is certified in its one home tile, the same keys in any tiling "
     "(test_slabs_are_used_and_threads_do_not_change_the_result)"),
    ("x_point_keys", re.compile(r"^axes = np\.flatnonzero\(np\.isfinite\(pk\.box\)\) if periodic else "
                                r"np\.zeros\((0, (None)?|1, np\.int64)\)$"),
     "an open packing passes periods=None, and slab_pair_keys then triangulates one tile without "
     "reading axes"),
    ("xǁShadowsǁ__init__", re.compile(r"^order = np\.argsort\(-\(x\[:, -1\] \+ r\), (kind=None)?\)$"),
     "numpy's default sort only reorders grains of equal reach: a tied grain never prunes another "
     "(its lowest stop over a cell is below its top, the other's), so each cell lists the same "
     "grains, ties in another order, and under() tests any listed grain"),
    ("xǁShadowsǁ__init__", re.compile(r"^dummy = np\.zeros\(2, np\.int64\)$"),
     "the counting pass (store False) never reads indptr or out"),
    ("xǁShadowsǁ__init__", re.compile(r"^fill = _fill\(xh, x\[:, -1\], r, order, lo, cell, counts, periodic, None, dummy, dummy\)$"),
     "store None is false in the kernel's `if store`: the same counting pass"),
    ("xǁShadowsǁ__init__", re.compile(r"^np\.where\(periodic, period, 2\.0\), indptr, grains\)$"),
     "_under reads period[a] only along periodic axes (the minimum image): an open axis' entry is never read"),
    ("xǁShadowsǁunder", re.compile(r"^p = np\.zeros\(\(points\.shape\[0\], 4\)\)$"),
     "_under reads columns 0-2 of p only: a spare fourth column"),
    ("x_bw_simplices", re.compile(r"^(p = np\.ascontiguousarray\(p, (dtype=None)?\)|w = np\.zeros\(p\.shape\[0\]\) if w is "
                                  r"None else np\.ascontiguousarray\(w, (dtype=None)?\))$"),
     "the caller (regular_simplices) passes float64 points and weights: the same arrays"),
    ("x_periodic_images", re.compile(r"^(k = max\(2, math\.ceil\(margin / L\)\)|"
                                     r"for s in range\((1 if one_sided else -k, k \+ 1|0 if one_sided else -k, k \+ 2)\):)$"),
     "the extra shifts fall outside the band (|s| L >= L + margin once k L >= margin, for x in [0, L)), "
     "and s = 0 is skipped anyway"),
    ("x__jitter", re.compile(r"^(k = \(k [-+] np\.uint64\((0x9E3779B97F4A7C15|\d+)\)\) \* np\.uint64\(0xBF58476D1CE4E5B9\)|"
                             r"k \^= k (>>|<<) np\.uint64\((3[12]|29|30)\)|k \*= np\.uint64\(\d+\))"),
     "another well-mixed hash of the owner (a constant or a shift of splitmix64 changed): its only "
     "requirements, deterministic per owner, in [-1, 1) and spread (test_jitter_is_spread...), hold"),
    ("x_morton_order", re.compile(r"^span = float\(\(x\.max\(axis=0\) - lo\)\.max\(\)\) or 2\.0$"),
     "the fallback span is used only when every point is the same: every cell number is 0 either way"),
    ("x_morton_order", re.compile(r"^for b in range\(bits (\+ 1, -1|- 1, -2), -1\):$"),
     "the extra bits are 0 for every point (bits above bits - 1 of q < 2**bits; numpy's shift by -1 "
     "gives 0): leading or trailing zeros of every key, the same order"),
    ("x_morton_order", re.compile(r"^key = \(key << 2\) \| \(\(q\[:, a\] >> b\) & 1\)$"),
     "each bit shifted in two places instead of one: the 60-bit keys still compare like the bit strings"),
    ("x_cross_edges", re.compile(r"^t = np\.repeat\(t, e\.shape\[0\] / max\(t\.size, 1\)\)$"),
     "e.shape[0] is t.size * D(D+1)/2: the float quotient is that exact integer, which np.repeat takes"),
]

# the set Voronoi (granet/network/_setvoronoi*.py)
#: The first bracket of bisector_crossing is only a start: it is widened (x4) until the sign
#: changes, then bisected to the same relative width, so any positive start brackets the root
#: and the result is the root to within the tolerance (the bits below it depend on the bracket)
_BRACKET = ("the bisection's first bracket: any positive span is widened until it holds the root, "
            "then bisected to the same tolerance (tests check the root to that tolerance)")
#: whether the samples are triangulated in slabs or at once: slab_simplices returns None and the
#: caller triangulates all samples, the same simplices (test_navigation_map_does_not_depend_on_the_slabs)
_SLAB_CHOICE = ("only decides whether the samples are triangulated in slabs or at once (None): the "
                "same simplices either way")
EQUIVALENT += [
    ("x_bisector_crossing", re.compile(r"^span = np\.linalg\.norm\(ci [-+] o\) \+ np\.linalg\.norm\(cj [-+] o\) "
                                       r"[-+] ri [-+] rj [-+] [12]\.0$"), _BRACKET),
    ("x_bisector_crossing", re.compile(r"^a, b = \+span, span$"),
     "the first a, b = +span, span only costs one widening: the loop sets a, b = -span, span again"),
    ("x_bisector_crossing", re.compile(r"^span \*= 5\.0$"), _BRACKET),
    ("x_bisector_crossing", re.compile(r"^while fa \* fb > 0 and span (<= 1e12|< 1000000000001\.0):"),
     "the widening's limit: span (a start times a power of 4) is never exactly 1e12 or between it and 1e12 + 1"),
    ("x_bisector_crossing", re.compile(r"^(while fa / fb > 0 and span < 1e12:|if fa / fb > 0:|if fa / fm <= 0:|"
                                       r"while fa \* fb >= 0 and span < 1e12:|if fa \* fb >= 0:)"),
     "x / y has the sign of x * y for finite non-zero y; they differ only when f is exactly 0 at a "
     "bracket end or midpoint, where both keep a bracket holding the root"),
    ("x_bisector_crossing", re.compile(r"^while b - a >= tol \* max\(1\.0, abs\(a\) \+ abs\(b\)\):"),
     "the stopping width's own boundary: a bracket exactly tol wide (in floating point) is halved once more"),
    ("x_ridge_measure", re.compile(r"^sel = \(nb >= t\) \| \(nb < 0\)"), "a simplex is never its own neighbour"),
    ("x_ridge_measure", re.compile(r"^ok = nb (> 0|>= 1)$"),
     "2D: an edge is kept from the simplex with the smaller number (nb > t), so a kept neighbour is never "
     "simplex 0 (the 3D line's twin mutants are killed)"),
    ("x_ridge_measure", re.compile(r"^nb = np\.where\(det >= 0, nbr\[t, lx\], nbr\[t, ly\]\)"),
     "det = 0 only for a tetrahedron of zero volume, which a Delaunay triangulation of distinct samples has not"),
    ("x_ridge_measure", re.compile(r"^mid = (0\.5 / \(P\[a\] \+ P\[b\]\)|1\.5 \* \(P\[a\] \+ P\[b\]\)|0\.5 \* \(P\[a\] - P\[b\]\))$"),
     "the apex of the fan of a closed ridge polygon: sum (A_i - M) x (A_i+1 - M) . n does not depend on M "
     "(the same M for all of an edge's tetrahedra), and +-(P[b] - P[a])/2 is parallel to n"),
    ("x_ridge_measure", re.compile(r"^other = np\.array\(\[\[x for x in range\(5\) if x not in \(i, j\)\]"),
     "the first two of range(5) without i, j < 4 are those of range(4): only columns 0 and 1 are read"),
    ("x_ridge_measure", re.compile(r"^face = np\.bincount\(inv, weights=w \* meas, \)$"),
     "inv takes every value 0..key.size-1: the counts have length key.size"),
    ("x__certified_pairs", re.compile(r"^(order = np\.argsort\(src, (kind=None)?\)|sr = np\.sort\(prow\[simp\[real\]\], \)|"
                                      r"distinct = \(np\.diff\(sr, \) > 0\)\.all\(axis=1\) & \(sr\[:, 0\] < n_grains\))$"),
     "a stable sort is not needed (the neighbours of a row in any order); np.sort and np.diff take "
     "axis -1, which is axis 1 here"),
    ("x__certified_pairs", re.compile(r"^np\.cumsum\(np\.bincount\(src, \), out=indptr\[1:\]\)$"),
     "every row has a sampled neighbour of another owner (the samples' triangulation is connected, "
     "and rows of a single owner would be a single grain, whose equal radii are not certified): "
     "src reaches mrows - 1, so the counts have length mrows anyway"),
    ("x__certified_pairs", re.compile(r"^indptr = np\.zeros\(mrows \+ 1, \)$"),
     "float64 CSR offsets hold the same small integers exactly, and numba's range() takes them"),
    ("x__certified_pairs", re.compile(r"^fst = np\.concatenate\(\[status\[bad\], np\.zeros\(etup\.shape\[(0\], (dtype=None)?|"
                                      r"1\], dtype=status\.dtype)\)\]\)$"),
     "fst is read only as fst == 3, which holds only among the failed proposals' statuses (first): "
     "the zeros after them, of any dtype or count, never match"),
    ("x__certified_pairs", re.compile(r"^self_ok = np\.concatenate\(\[np\.zeros\(int\(bad\.sum\(\)\), (dtype=None)?\), "
                                      r"np\.ones\(etup\.shape\[0\], dtype=bool\)\]\)$|"
                                      r"^self_ok = np\.concatenate\(\[np\.zeros\(int\(bad\.sum\(\)\), dtype=bool\), "
                                      r"np\.ones\(etup\.shape\[0\], (dtype=None)?\)\]\)$"),
     "repair reads self_ok only as a truth value: 0.0 and 1.0 read as False and True"),
    ("x__edge_conflicts", re.compile(r"^def x__edge_conflicts\(x, rad, tuples, v, grid, indptr, indices, tol, workers=2\):$"),
     "the only caller (_certified_pairs) passes workers"),
    ("x__edge_conflicts", re.compile(r"^if tuples\.shape\[1\] < 2:$"),
     "k1 = D + 1 >= 3, so the early return is skipped; but fewer than two tuples share no face, and "
     "the second early return gives the same empty arrays"),
    ("x__edge_conflicts", re.compile(r"^return np\.zeros\(\(0, k1\), np\.int64\), np\.zeros\(\((1, d\)\), np\.zeros\(0\)|"
                                     r"0, d\)\), np\.zeros\(1\))$"),
     "a spare row of ev or entry 0 of eR after the failed proposals': fv and fR are read at the "
     "proposals' rows only (ftup's), and |R| max with 0 added is unchanged (R[bad] is not empty "
     "when they are read)"),
    ("x__edge_conflicts", re.compile(r"^x, rad, edges\[a:b\], v1\[a:b\], v2\[a:b\], grid, (None, indices|indptr, None), tol\)\)$"),
     "check_edges takes the CSR adjacency but never reads it (an edge point whose ball reaches past "
     "the grid's shortlist is skipped as far outside the packing)"),
    ("x__edge_conflicts", re.compile(r"^etup = np\.sort\(np\.column_stack\(\[edges\[hit\], intr\[hit\]\]\), \)$"),
     "np.sort's default axis -1 is axis 1 of these 2D rows"),
    ("x_set_edges", re.compile(r"^slabs=False, stage=None, vertices=False\):$"), _SLAB_CHOICE),
    ("x_set_edges", re.compile(r"^vt, vp = np\.zeros\(\((0, x\.shape\[1\] - 1|0, x\.shape\[1\] \+ 2|1, x\.shape\[1\] \+ 1)\), np\.int64\), "
                               r"np\.zeros\(\(0, x\.shape\[1\]\)\)$|"
                               r"^vt, vp = np\.zeros\(\(0, x\.shape\[1\] \+ 1\), np\.int64\), np\.zeros\(\(1, x\.shape\[1\]\)\)$"),
     "no vertices: an empty tuple array of any width has no pair; a tuple (0, ..., 0) has no two "
     "different rows, so it is never the face of a far pair; a spare point is never indexed"),
    ("x_surface_samples", re.compile(r"^n_keys = int\(key\.max\(\)\) \+ (2 if key\.size else 1|1 if key\.size else 2)$"),
     "one more draw at the end of the generator's stream (numpy's uniform and normal fill in order, "
     "so keys 0..max get the same numbers), or a count for no rows at all, where nothing is drawn for"),
    ("x_surface_samples", re.compile(r"^v = v - 2\.0 \* w \* c \+ 2\.0 \* np\.cross\(qv, c\)"),
     "the rotation by the conjugate quaternion (w, -qv): still a rotation, and the inverse of a uniform "
     "random rotation (normal 4-vectors) is uniform too, so the patterns are as randomly turned"),
    ("x_surface_samples", re.compile(r"^h = \(key\[row\]\.astype\(np\.uint64\) [*/] np\.uint64\(\d+\) [-+] "
                                     r"k\.astype\(np\.uint64\) [*/] np\.uint64\(\d+\)\)$"),
     "another hash of (grain, sample index) for the radial jitter: it stays in [0, 1e-4) of the radius "
     "and a function of the grain (its images alike), all it must be to break the samples' "
     "cocircularity (the certified vertices are exact whatever the sample positions)"),
    ("x_surface_samples", re.compile(r"^u = \(h % np\.uint64\(1 << 20\)\)\.astype\(float\) / float\((2 << 20|1 << 21)\)$"),
     "u in [0, 1/2) instead of [0, 1): a radial jitter half as deep, still deterministic per grain and "
     "sample and below 1e-4 of the radius (see the hash above)"),
    ("x_surface_samples", re.compile(r"^pts = centres\[row\] - \(rho\[row\] \* \(1\.0 - 1e-4 \* u\)\)\[:, None\] \* v$"),
     "each pattern turned through its centre (v -> -v): in 2D a phase shifted by pi, uniform as "
     "before; in 3D the mirror image of a uniformly turned Fibonacci pattern, as even a covering"),
    ("x__circumcentres", re.compile(r"^a\[flat\] = (None|np\.eye\(a\.shape\[2\]\))$"),
     "the flat simplices' matrix is a placeholder so that the batch solve goes through (a is square: "
     "shape[2] is shape[1]; NaN rows solve to NaN without error): their result is replaced by the centroid"),
    ("x__circumcentres", re.compile(r"^size = np\.abs\(a\)\.max\(axis=\(1, 2\)\) \*\* a\.shape\[2\]$"),
     "a is (T, D, D): shape[2] is shape[1]"),
    ("x_set_edges", re.compile(r"^stats, threads\(None\)\)$"),
     "the certification's threads only cut the proposals in chunks for the same kernels: the same "
     "arrays (test_certification_in_chunks_changes_nothing_2d)"),
    ("x_set_edges", re.compile(r"^keep = \(ra < n_grains\) \| \(rb <= n_grains\)$"),
     "the keys are lo * m + hi of two different rows, so ra < rb: rb = n_grains means ra < n_grains, kept anyway"),
    ("x_set_edges", re.compile(r"^vt, vp = np\.zeros\(\(0, x\.shape\[1\] \+ 1\), (None)?\), np\.zeros\(\(0, x\.shape\[1\]\)\)$"),
     "no vertices (equal radii or exact=False): an empty tuple array of any dtype has no row to read"),
    ("x_set_edges", re.compile(r"^(None|)\) if slabs else None$"),
     "the threads of the slab triangulation decide only whether slabs pay (one per thread) and how "
     "many run at once: " + _SLAB_CHOICE),
    ("x_set_edges", re.compile(r"^simp = slab_simplices\(pts, prow, prow (<=|<) n_grains, (4\.0 \* |4\.0 / |5\.0 \* )float\(rad\.max\(\)\),$"),
     "the slabs' overlap and the originals whose samples the closure check follows only decide "
     "whether the slabs close up, which slab_simplices checks (else None): " + _SLAB_CHOICE),
    ("x_set_edges", re.compile(r"^stage = stage or \(lambda name: (0|1|\"XXXX\")\)$"),
     "the stage callback's return value is never read"),
    ("x_far_face_points", re.compile(r"np\.ascontiguousarray\((tuples|simp), (dtype=None)?\)"),
     "the vertex tuples are int64 and the simplices int32 (scipy's): the compiled kernels give the "
     "same hits for either integer type (the keys are int64 through the int64 row count m)"),
    ("x_far_face_points", re.compile(r"^open_\[hit\] = None"), "numpy stores None as False in a bool array"),
    ("x_far_face_points", re.compile(r"\.reshape\(-2, dim\)"), "numpy reads any negative size as 'unknown', like -1"),
    ("x__cuts", re.compile(r"^key = np\.zeros\(cell\.shape\[0\], (dtype=None)?\)$"),
     "a float64 key of small integer cells: exact, the same groups"),
    ("x__cuts", re.compile(r"^key = key \* \(int\(cell\[:, a\]\.max\(\)\) (\+ 1\) - cell|\+ 2\) \+ cell)\[:, a\]$"),
     "still one key per cell (negated, or with a larger base): the same columns"),
    ("x__cuts", re.compile(r"^order = np\.argsort\(key, (kind=None)?\)$"),
     "the columns' maxima do not depend on the order within a column"),
    ("x__cuts", re.compile(r"^for c in np\.quantile\(z, np\.arange\(count\) / count\):"),
     "the extra quantile 0 is z.min(), less than one overlap (> 0) above z.min(): never a cut"),
    ("x__closed", re.compile(r"^seen = np\.zeros\(pts\.shape\[0\], (dtype=None)?\)$"),
     "a float array of 0/1 tests the same in .all()"),
    ("x__closed", re.compile(r"^if not (open_facets|single)\.shape\[1\]:$"),
     "an empty facet array takes the general path, which returns True for it too"),
    ("x__closed", re.compile(r"^return True$"),
     "ConvexHull fails only on degenerate samples, whose slabs qhull already refused (ghosts: None)",
     re.compile(r"^return False$")),
    ("x__closed", re.compile(r"^return bool\(\(dist < tol\)\.all\(axis=1\)\.any\(axis=1\)\.all\(\)\)$"),
     "the tolerance's own boundary: no rounded distance equals it"),
    ("x__slab", re.compile(r"^cert\[ask\] = d \* d > r2\[ask\] - 1e-9 \* \(r2\[ask\] \+ tol_len \* tol_len\)$"),
     "the tolerance's own boundary: no rounded distance equals it"),
    ("x__closed", re.compile(r"^f = np\.sort\(open_facets, \)"), "np.sort's default axis -1 is axis 1 here"),
    ("x__distinct", re.compile(r"^s = np\.sort\(rows, \)$"), "np.sort's default axis -1 is axis 1 here"),
    ("x__slab", re.compile(r"^if \(simp > x\.shape\[0\]\)\.any\(\):"),
     "the ghosts are the 2^D corners of a box around every sample, all vertices of the hull: when one "
     "is used they all are, so some index exceeds x.shape[0]"),
    ("x__slab", re.compile(r"^R = np\.sqrt\(np\.maximum\(r2, 1\.0\)\)$"),
     "a larger R certifies fewer spheres without the query; the exact KD-tree test decides the others"),
    ("x__slab", re.compile(r"^cert = \(cz - R >= lo\) & \(cz \+ R < hi\)$|^cert = \(cz - R > lo\) & \(cz \+ R <= hi\)$"),
     "a sphere touching the slab's bound from inside: the samples beyond the bound are on or outside it"),
    ("x__slab", re.compile(r"^d, _ = tree\.query\(centre\[ask\], \)$"), "k=1 is cKDTree.query's default"),
    ("x_slab_simplices", re.compile(r"^hi = home_hi \+ overlap if (\(k < len\(bounds\) - 2\) or True|k <= len\(bounds\) - 2|"
                                    r"k < len\(bounds\) \+ 2) else np\.inf$"),
     "the top slab's home_hi is inf, and inf + overlap = inf"),
    ("x_slab_simplices", re.compile(r"^with ThreadPoolExecutor\(max_workers=None\) as pool:$"),
     "the pool's size only changes how many slabs run at once"),
    ("x_in_chunks", re.compile(r"^with ThreadPoolExecutor\(max_workers=None\) as pool:$"),
     "the pool's size only changes how many chunks run at once (the same chunks)"),
    ("x_slab_simplices", re.compile(r"^(if workers < 2 or s (<=|<) [23] \* MIN_SLAB_SAMPLES:|workers = threads\(None\))$"),
     _SLAB_CHOICE),
    ("x_slab_simplices", re.compile(r"^if not _closed\(pts, None, simp, "),
     "a stricter closure check (every sample, not only the originals' ones, in a kept simplex): "
     + _SLAB_CHOICE),
    ("x_slab_simplices", re.compile(r"^idx = np\.flatnonzero\(\(z >= lo\) & \(z <= hi\)\)$"),
     "a sample exactly at a slab's top (a quantile plus the overlap) joins it: its simplices are "
     "certified against all samples (not strictly equivalent: measure zero)"),
]

#: Mutation kinds not generated. "XX" padding and upper/lower case of a string
#: literal change how an error message looks, not what it names; tests check
#: messages by content (pytest.raises(match=...)), so these mutants only measure
#: whether a test pins the exact spelling. Other string mutations stay.
DISABLED = ["string.wrap", "string.upper", "string.lower"]

PYTEST_ARGS = ["-p", "no:cacheprovider", "-p", "no:randomly", "-m", "not realdata and not slow"]



# the navigation map's entry point (granet/network/_navigation.py), 23 December
_NAV_THREADS = "the threads only split the same work (the results are those of one thread): speed only"
EQUIVALENT += [
    ("x__tessellation_pairs", re.compile(r"^stage = stage or \(lambda name: 0\)$"),
     "the stage callback's return value is never read"),
    ("x__tessellation_pairs", re.compile(r"^margin = 4\.0 \* float\(r\.max\(\)\) \+ limit$"),
     "a band of periodic images wider than needed: images farther than 3 r_max + max_gap from the "
     "box are no first neighbours of a grain inside; the same pairs, more points only"),
    ("x__tessellation_pairs", re.compile(r'^tri = ""$'),
     "tri is read only with faces, and every path that asks for faces sets it first"),
    ("x__tessellation_pairs", re.compile(r"one_sided=None\)$|faces, None, workers\)$"),
     "one_sided None is falsy like False: the same two-sided band"),
    ("x__tessellation_pairs", re.compile(r"^res = set_edges\(.*, full=faces, workers=None,$|"
                                         r"^res = set_edges\(.*, full=faces, slabs=closed, stage=stage, vertices=bounded\)$|"
                                         r"^out = point_keys\(.*, (one_sided|False), None\)$"), _NAV_THREADS),
    ("x__tessellation_pairs", re.compile(r"^\(np\.zeros\(0, np\.int64\), np\.zeros\(\(1, pk\.dim\)\)\)$"),
     "the witness points of far pairs are read only when there are far pairs (_inside_keys returns "
     "the near keys at once): a spare row of none"),
    ("x__tessellation_pairs", re.compile(r'^face = ""$|^face = None$'),
     "overwritten before it is read: face is returned only with faces, and both branches set it"),
    ("x__tessellation_pairs", re.compile(r"^face = fm\[np\.minimum\(pos, fk\.size \+ 1\)\]$"),
     "every pair key is a ridge pair of the same tessellation, so searchsorted finds it (pos < "
     "fk.size) and the clamp never acts"),
    ("x_navigation_map", re.compile(r"^pairs, gap, face = np\.zeros\(\(0, (2|3)\), (None|np\.int64)?\), np\.zeros\(0\), np\.zeros\(0\)$"),
     "Neighbours makes an int64 (P, 2) table of the pairs: an empty array of any float dtype or "
     "width is the same empty table (test_fewer_than_two_grains_have_an_empty_navigation_map)"),
    ("x_navigation_map", re.compile(r"^show = n (>= 100_000|> 100_000|>= 100001) if (\(progress is None\) and False|progress is None) else bool\(progress\)$"),
     "whether the progress bar shows by default: display only"),
    ("x_navigation_map", re.compile(r"^faces, None, stage\)$"), _NAV_THREADS),
    ("xǁ_Stagesǁ__exit__", re.compile(r"^if exc\[1\] is None:"),
     "an exception's type and value are None together (a normal exit) or both set"),
    ("xǁ_Stagesǁ__init__", re.compile(r"^self\.started = None$"), "only truth-tested: None is falsy like False"),
]

def write_config(group, modules, tests):
    cfg = ROOT / "setup.cfg"
    if cfg.exists() and "[mutmut]" not in cfg.read_text():
        sys.exit("setup.cfg exists and is not ours: refusing to overwrite it")
    lines = ["[mutmut]",
             "source_paths = granet",
             f"mutants_dir = build/mutation/{group}",
             "also_copy =\n    granet/datasets/data\n    datasets",
             "only_mutate =" + "".join(f"\n    {m}" for m in modules),
             "pytest_add_cli_args =" + "".join(f"\n    {a}" for a in PYTEST_ARGS),
             "pytest_add_cli_args_test_selection =" + "".join(f"\n    {t}" for t in tests),
             "disable_mutation_types =" + "".join(f"\n    {t}" for t in DISABLED),
             "timeout_multiplier = 3.0", "timeout_constant = 3.0", ""]
    cfg.write_text("\n".join(lines))
    return cfg


STATUS = re.compile(r"^\s*([\w.]+__mutmut_\d+):\s*(.+?)\s*$")


def mutated_lines(mutants_dir, keys):
    """{mutant name: the lines it changes, as '- old' / '+ new'} from mutmut's mutated sources."""
    out = {}
    by_module = {}
    for k in keys:
        mod, _, fn = k.rpartition(".")
        by_module.setdefault(mod, []).append((k, fn))
    for mod, items in by_module.items():
        path = mutants_dir / (mod.replace(".", "/") + ".py")
        if not path.exists():
            continue
        src = path.read_text()
        lines = src.splitlines()
        funcs = {n.name: lines[n.lineno - 1:n.end_lineno] for n in ast.walk(ast.parse(src))
                 if isinstance(n, ast.FunctionDef)}
        for k, fn in items:
            base = fn.rsplit("__mutmut_", 1)[0]
            orig, mut = funcs.get(base + "__mutmut_orig"), funcs.get(fn)
            if orig is None or mut is None:
                continue
            # the def line differs by the function's name; compare it without (defaults mutate)
            orig = [orig[0].replace(base + "__mutmut_orig", base)] + orig[1:]
            mut = [mut[0].replace(fn, base)] + mut[1:]
            diff = difflib.unified_diff(orig, mut, lineterm="", n=0)
            out[k] = [f"{d[0]} {d[1:].strip()}" for d in diff
                      if d[:1] in "+-" and not d.startswith(("+++", "---"))]
    return out


def equivalent(key, changed):
    """The reason a survivor is accepted, or None."""
    fn = _function(key)
    new = [c[2:] for c in changed if c.startswith("+ ")]
    removed = [c[2:] for c in changed if c.startswith("- ")]
    if not new:
        return None
    for func, pattern, why, *was in EQUIVALENT:
        if func in ("*", fn) and all(pattern.search(line) for line in new) and \
                all(was[0].search(line) for line in removed[:1] if was):
            return why
    return None


def _function(key):
    """The mutated function of a mutant name (``x_f`` of ``pkg.mod.x_f__mutmut_3``)."""
    return key.rpartition(".")[2].rsplit("__mutmut_", 1)[0]


def _exit_codes(mutants_dir):
    """{meta file: {mutant: exit code}} of a group's cached results."""
    return {m: json.loads(m.read_text())["exit_code_by_key"] for m in mutants_dir.rglob("*.meta")}


#: mutmut exit codes of the mutants that --survivors runs again: survived, no tests, timeouts and
#: not yet checked (an interrupted run)
RETRY = {None, 0, 5, 33, 36, -24, 24, 152, 255}
#: exit codes of a test process killed by SIGABRT (-6 as a signal, 134 through a shell)
CRASH = {-6, 134}


def _mutmut_env(mdir):
    """The environment of a mutmut run: numba kernels compiled with bounds checks.

    A mutant that allocates a kernel's array too small (e.g. the bucket records of
    ``sender_csr``) makes the compiled kernel write past its end, silently: without bounds
    checks the tests can pass on corrupted memory. With ``NUMBA_BOUNDSCHECK=1`` such a
    write raises. The kernels of this run are cached apart (``NUMBA_CACHE_DIR``) so that
    code compiled without the checks is never loaded.
    """
    return dict(os.environ, NUMBA_BOUNDSCHECK="1", NUMBA_CACHE_DIR=str(mdir / "numba-cache"))


def run_group(group, children, show, survivors_only=False, only=()):
    modules, tests = GROUPS[group]
    mdir = ROOT / "build" / "mutation" / group
    old, names = {}, []
    if survivors_only:
        # a new test cannot un-kill a mutant: run only the previous survivors (with the current
        # tests), keep every other verdict. mutmut resets all verdicts when the test selection
        # changes, so the old ones are put back afterwards.
        old = _exit_codes(mdir)
        old_hashes = {m: json.loads(m.read_text())["hash_by_function_name"] for m in old}
        names = sorted(k for codes in old.values() for k, v in codes.items() if v in RETRY
                       and (not only or any(fnmatch.fnmatchcase(k, p) for p in only)))
        # kept on disk too: an interrupted run must not lose the verdicts mutmut resets
        (mdir / "verdicts-before-survivors.json").write_text(json.dumps({str(m): c for m, c in old.items()}))
    elif only:  # a first run restricted to some functions: mutmut takes the globs as names
        names = list(only)
    cfg = write_config(group, modules, tests)
    try:
        log = ROOT / "build" / "mutation" / f"{group}.log"
        log.parent.mkdir(parents=True, exist_ok=True)
        if not survivors_only or names:
            with open(log, "w") as fh:
                run = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(children),
                                      *names], cwd=ROOT, check=False, stdout=fh, stderr=subprocess.STDOUT,
                                     env=_mutmut_env(mdir))
            if run.returncode != 0 and not old:  # e.g. the tests fail without mutants: no result is meaningful
                tail = log.read_text(errors="replace").splitlines()[-15:]
                sys.exit(f"mutmut run failed for group {group} (see {log}):\n" + "\n".join(tail))
        again = []
        for meta, codes in old.items():
            data = json.loads(meta.read_text())
            new = data["exit_code_by_key"]
            # a function edited since the cached run has new mutants under the old names: its
            # verdicts are not put back, its mutants are run again below
            edited = {f for f, h in data["hash_by_function_name"].items() if old_hashes[meta].get(f) != h}
            for k, v in codes.items():
                if k not in names and new.get(k) is None and _function(k) not in edited:
                    new[k] = v
            again += [k for k, v in new.items() if v is None and _function(k) in edited]
            meta.write_text(json.dumps(data, indent=4))
        if again:
            with open(log, "a") as fh:
                subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", str(children),
                                *sorted(again)], cwd=ROOT, check=False, stdout=fh, stderr=subprocess.STDOUT,
                               env=_mutmut_env(mdir))
        out = subprocess.run([sys.executable, "-m", "mutmut", "results", "--all", "true"], cwd=ROOT,
                             capture_output=True, text=True, check=False).stdout
        status = {m.group(1): m.group(2) for m in map(STATUS.match, out.splitlines()) if m}
        # mutmut names any exit code it does not know "suspicious": SIGABRT (a test process that
        # aborts, e.g. scipy's nnls given a matrix without columns) fails a test run as surely as a
        # failed assertion, so it counts as detected (listed for review, like the timeouts)
        codes = {k: v for c in _exit_codes(mdir).values() for k, v in c.items()}
        for k, v in status.items():
            if v == "suspicious" and codes.get(k) in CRASH:
                status[k] = "crashed"
        survivors = sorted(k for k, v in status.items() if v in ("survived", "no tests", "suspicious"))
        timeouts = sorted(k for k, v in status.items() if v == "timeout")
        crashed = sorted(k for k, v in status.items() if v == "crashed")
    finally:
        cfg.unlink()
    changed = mutated_lines(mdir, survivors)
    accepted, real = {}, []
    for k in survivors:
        why = equivalent(k, changed.get(k, []))
        if why:
            accepted[k] = why
        else:
            real.append(k)
    diffs = {k: "\n".join(changed.get(k, [])) for k in real} if show else {}
    counts = module_counts(status, accepted)
    total = sum(c["total"] for c in counts.values())
    unchecked = sum(1 for v in status.values() if v == "not checked")
    print(f"\n== {group}: {total} mutants, {len(real)} surviving, {len(accepted)} accepted as equivalent"
          + (f", {unchecked} NOT CHECKED (fractions below count them as survivors)" if unchecked else ""))
    for mod, c in counts.items():
        print(f"  {mod}: {c['total']} mutants, {c['killed']} killed, {c['timeout']} timeouts, "
              f"{c['survived']} survived ({c['equivalent']} equivalent), surviving fraction "
              f"{(c['survived'] - c['equivalent']) / max(c['total'], 1):.1%}")
    for k in real:
        print(f"  SURVIVED {k} ({status[k]})")
        if k in diffs:
            print("    " + diffs[k].strip().replace("\n", "\n    "))
    for k in timeouts:
        print(f"  timeout {k} (counted as killed; re-run it alone if the machine was busy)")
    for k in crashed:
        print(f"  crashed {k} (the test process aborted: counted as killed)")
    for k, why in accepted.items():
        print(f"  equivalent {k}: {why}")
    return total, len(real), len(accepted), unchecked


def module_counts(status, accepted):
    """{module: counts of its mutants by outcome}; "survived" includes the equivalent ones,
    "timeout" counts as killed (the mutant hangs the tests) but is listed for review."""
    out = {}
    for k, v in status.items():
        if v == "skipped":
            continue
        c = out.setdefault(k.rsplit(".", 1)[0], dict(total=0, killed=0, timeout=0, survived=0, equivalent=0))
        c["total"] += 1
        if v in ("killed", "caught by type check", "segfault", "crashed"):
            c["killed"] += 1
        elif v == "timeout":
            c["timeout"] += 1
        else:
            c["survived"] += 1
            c["equivalent"] += k in accepted
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("groups", nargs="*", help=f"groups to run (default all): {', '.join(GROUPS)}")
    ap.add_argument("--children", type=int, default=max(1, (os.cpu_count() or 2) // 2))
    ap.add_argument("--show", action="store_true", help="print each survivor's diff")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--clean", action="store_true",
                    help="forget the groups' cached results first (build/mutation/GROUP)")
    ap.add_argument("--survivors", action="store_true",
                    help="run again only the cached survivors, timeouts and unchecked mutants (after adding tests)")
    ap.add_argument("--only", action="append", default=[], metavar="GLOB",
                    help="only the mutants whose names match (repeatable), e.g. "
                         "'granet.network._setvoronoi.x_set_edges*'; with --survivors, only those of the "
                         "cached survivors (a module of a group stopped for time)")
    a = ap.parse_args(argv)
    if a.list:
        for g, (mods, tests) in GROUPS.items():
            print(f"{g}: {' '.join(mods)}  <-  {' '.join(tests)}")
        return 0
    if shutil.which("mutmut") is None:
        try:
            import mutmut  # noqa: F401
        except ImportError:
            sys.exit('mutmut is not installed: pip install "mutmut>=3.3"')
    groups = a.groups or list(GROUPS)
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        sys.exit(f"unknown groups {unknown}; use {', '.join(GROUPS)}")
    if a.clean:  # mutmut keeps which test covers which function; a new function needs fresh stats
        for g in groups:
            shutil.rmtree(ROOT / "build" / "mutation" / g, ignore_errors=True)
    total = real = accepted = unchecked = 0
    for g in groups:
        t, r, e, u = run_group(g, a.children, a.show, a.survivors, tuple(a.only))
        total, real, accepted, unchecked = total + t, real + r, accepted + e, unchecked + u
    if total:
        checked = max(total - unchecked, 1)
        print(f"\nall groups: {total} mutants, {real} surviving ({real / checked:.1%} of the checked), "
              f"{accepted} accepted equivalent ({accepted / checked:.1%})"
              + (f", {unchecked} NOT CHECKED" if unchecked else ""))
    return 1 if real else 0


if __name__ == "__main__":
    sys.exit(main())

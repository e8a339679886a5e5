"""``import granet`` loads the core pipeline only; the rest (and numba) loads on first use.

Each check runs in a fresh interpreter: this test session has imported everything.
"""

import json
import subprocess
import sys

HEAVY = ["granet.analysis", "granet.frames", "granet.plot", "granet.report", "granet.ensembles", "granet.generate",
         "granet.io", "granet.datasets", "matplotlib", "scipy.stats", "tqdm"]


def fresh(code):
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_import_granet_loads_no_optional_stage():
    loaded = fresh("import sys, json, granet; "
                   f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    assert loaded == []


def test_lazy_names_resolve_and_are_listed():
    got = fresh(
        "import sys, json, granet as gn\n"
        "names = ['analysis', 'plot', 'report', 'ensembles', 'generate', 'io', 'datasets',"
        " 'ensemble', 'Ensemble']\n"
        "listed = all(n in dir(gn) for n in names)\n"
        "ok = callable(gn.analysis.fit_gamma) and callable(gn.plot.grains) and callable(gn.ensemble)\n"
        "same = gn.Ensemble is gn.ensembles.Ensemble and gn.io is sys.modules['granet.io']\n"
        "from granet import report\n"
        "print(json.dumps([listed, ok, same, report is gn.report, 'scipy.stats' in sys.modules]))")
    assert got == [True, True, True, True, True]


def test_unknown_attribute_is_an_attribute_error():
    got = fresh("import json, granet\n"
                "try:\n    granet.no_such_thing\nexcept AttributeError as e:\n"
                "    print(json.dumps(str(e)))")
    assert "no_such_thing" in got


def test_lazy_kernels_compile_call_each_other_and_pickle():
    """numba loads on the first kernel compilation, also on several threads at once; kernels
    calling kernels (group_by_key inside _pair_first) compile (or load from the disk cache)
    together; a kernel pickles by reference."""
    got = fresh(
        "import sys, json, pickle, threading, numpy as np\n"
        "from granet import _sorting, _jit\n"
        "from granet.transmissions import _transmission\n"
        "_jit.INTERPRET_SECONDS = 0  # compile on the first call, whatever the size\n"
        "before = _sorting._pair_first.dispatcher is None and 'numba' not in sys.modules\n"
        "lo = np.array([2, 0, 2, 0, 1]); hi = np.array([3, 1, 3, 2, 2])\n"
        "res = []\n"
        "ts = [threading.Thread(target=lambda: res.append(_sorting._pair_first(lo, hi, 4).tolist()))"
        " for _ in range(3)]\n"
        "[t.start() for t in ts]; [t.join() for t in ts]\n"
        "import numba\n"
        "disp = isinstance(_sorting.group_by_key.dispatcher, numba.core.registry.CPUDispatcher)\n"
        "callee = _transmission.group_by_key is _sorting.group_by_key  # one kernel, wherever imported\n"
        "again = pickle.loads(pickle.dumps(_sorting.group_by_key)) is _sorting.group_by_key\n"
        "print(json.dumps([before, res, disp, callee, again]))")
    before, res, disp, callee, again = got
    assert before  # importing the kernels' modules made no dispatcher
    assert res == [[1, 3, 4, 0]] * 3  # (0,1) at 1, (0,2) at 3, (1,2) at 4, (2,3) at 0
    assert disp and callee and again


def test_small_calls_run_as_plain_python_and_large_ones_compile():
    """A kernel runs its Python function while the call is small and the kernel's time as
    plain Python is within budget, then compiles; both give the same result."""
    got = fresh(
        "import sys, json, numpy as np\n"
        "from granet import _sorting, _jit\n"
        "small = np.array([2, 0, 2, 1])\n"
        "a = _sorting.group_by_key(3, small)\n"
        "plain = [not _jit.compiled(_sorting.group_by_key), 'numba' in sys.modules]\n"
        "big = np.arange(_jit.INTERPRET + 1) % 3\n"
        "b = _sorting.group_by_key(3, big)\n"
        "c = _sorting.group_by_key(3, small)  # compiled now: stays compiled\n"
        "ref = np.argsort(big, kind='stable')\n"
        "print(json.dumps(plain + [_jit.compiled(_sorting.group_by_key), a[0].tolist(),\n"
        "      c[0].tolist(), bool((b[0] == ref).all()), b[1].tolist()]))")
    not_compiled, numba_loaded, now_compiled, a, c, big_ok, ptr = got
    assert not_compiled and not numba_loaded  # a small call imports no numba
    assert now_compiled and big_ok and a == c == [1, 3, 0, 2]
    n = (1 << 16) + 1
    assert ptr == [0, (n + 2) // 3, (n + 2) // 3 + (n + 1) // 3, n]


def test_kernels_compile_without_a_writable_cache_folder():
    """numba refuses ``cache=True`` when no cache folder is writable ($NUMBA_CACHE_DIR,
    __pycache__, ~/.cache/numba): granet then compiles in memory and warns once, naming
    NUMBA_CACHE_DIR."""
    got = fresh(
        "import json, warnings, numpy as np\n"
        "from granet import _sorting, _jit, GranetWarning\n"
        "_jit.INTERPRET_SECONDS = 0  # compile on the first call, whatever the size\n"
        "import numba.core.caching as caching  # after granet: its kernels are still lazy\n"
        "def read_only(self):\n"
        "    raise OSError('read-only file system')\n"
        "caching._CacheLocator.ensure_cache_path = read_only\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    perm, ptr = _sorting.group_by_key(3, np.array([2, 0, 2, 1]))\n"
        "    first = _sorting._pair_first(np.array([1, 0, 1]), np.array([2, 1, 2]), 3)\n"
        "ours = [str(x.message) for x in w if issubclass(x.category, GranetWarning)]\n"
        "print(json.dumps([perm.tolist(), ptr.tolist(), first.tolist(), ours,\n"
        "                  type(_sorting.group_by_key._cache).__name__]))")
    perm, ptr, first, warned, cache = got
    assert perm == [1, 3, 0, 2] and ptr == [0, 1, 2, 4] and first == [1, 0]
    assert len(warned) == 1 and "NUMBA_CACHE_DIR" in warned[0]
    assert cache == "NullCache"  # compiled in memory only

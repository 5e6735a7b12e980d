"""Mutation testing of collide: plant one small plausible bug at a time, run the tests.

Usage (from the repository root; results in benchmarks/mutation.json, resumable)::

    python scripts/mutate.py list                     # the selected mutants
    python scripts/mutate.py run --jobs 2 --only pending+survived \
        --tests-extra 'tests/test_mutation_*.py'      # nice -n 10, one tree each; a survivor
                                                      # of the suite then runs the new tests
    python scripts/mutate.py report                   # kill rates before/after, survivors

See docs/mutation.md for the method and the last results.

Mutants are generated from the AST of each module (only the source segment of the
mutated node is replaced, so the rest of the file is byte-identical) with these
operators: ``binop`` (+ <-> -, * <-> /), ``drop`` (a + b -> a or b: a dropped term or
factor), ``const`` (int + 1, float * 0.8: 0.5 -> 0.4), ``exp`` (a**p -> a**(p - 1/2)),
``cmp`` (< <-> <=, > <-> >=, == <-> !=), ``args`` (first two arguments of a call
swapped), ``str`` ("force" <-> "geometric"), ``neg`` (-x -> x), ``bool`` (and <-> or,
True <-> False), ``stmt`` (an assignment deleted: a dropped half-kick) and hand-written
mutants (``HAND``: a mass in place of m_eff, ...). Raise statements, f-strings and
docstrings are not mutated. From all candidates a fixed number per module is drawn
(seeded, round-robin over operators), so the list is reproducible.

Each mutant runs in its own copy of ``collide/`` under a fixed per-worker path with a
fresh ``NUMBA_CACHE_DIR``: empty for mutants of numba-compiled modules (kernel,
neighbours, space, and the laws in _generated.py, which numba's cache does not track);
for the others a copy of a cache warmed on the unmutated tree at the same path (numba
checks each compiled file's path, size and mtime, which the copy keeps, and those files
are unmutated). Outcome: killed (a test failed), survived, timeout, or incompetent (the
package does not import).
"""

from __future__ import annotations

import argparse
import ast
import glob
import hashlib
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from itertools import zip_longest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "mutation.json"
WORK = Path(os.environ.get("MUTATE_WORK", "/tmp/collide-mut"))
NUMBA_MODULES = {"collide/dem/kernel.py", "collide/dem/neighbours.py", "collide/dem/space.py",
                 "collide/_generated.py", "collide/contact.py"}

# module -> (mutants drawn, test files: cheap first, pytest stops at the first failure)
T = "tests/"
C = T + "test_collision.py::"
DC = T + "test_dem_collision.py::"
MODULES = {
    "collide/_generated.py": (10, [T + "test_materials.py", T + "test_symbolic.py",
                                   T + "test_scaling_properties.py",
                                   DC + "test_restitution_unequal_spheres",
                                   DC + "test_elastic_force_is_minus_energy_gradient"]),
    "collide/ode.py": (5, [C + "test_ode_matches_reference",
                           C + "test_ode_durations_and_compression",
                           C + "test_force_end_precedes_geometric_end"]),
    "collide/fast.py": (5, [C + "test_fast_scalar_and_shape",
                            C + "test_fast_at_points_not_used_in_the_fit",
                            C + "test_fast_on_the_grid_and_beyond",
                            T + "test_restitution_properties.py"]),
    "collide/collision.py": (6, [C + "test_bad_b", C + "test_bad_choices_and_speed",
                                 C + "test_pade_matches_force_end_to_its_published_accuracy",
                                 C + "test_si_over_decades", C + "test_lammps_measurement",
                                 C + "test_cli_b_json", T + "test_restitution_properties.py",
                                 T + "test_scaling_properties.py"]),
    "collide/scaling.py": (5, [T + "test_scaling.py", T + "test_scaling_properties.py"]),
    "collide/materials.py": (5, [T + "test_materials.py", T + "test_scaling.py",
                                 C + "test_si_over_decades"]),
    "collide/dem/kernel.py": (10, [DC + "test_restitution_unequal_spheres",
                                   DC + "test_restitution_at_default_step",
                                   DC + "test_elastic_force_is_minus_energy_gradient",
                                   T + "test_dem_conservation.py", T + "test_dem_neighbours.py",
                                   # the layout, threads and failure checks (issue 11)
                                   T + "test_dem_layout.py"]),
    "collide/dem/neighbours.py": (6, [T + "test_dem_neighbours.py"]),
    "collide/dem/simulate.py": (6, [T + "test_dem_collision.py", T + "test_dem_run.py",
                                    T + "test_dem_conservation.py"]),
    # (its tests compile cold in fresh processes, with caches of their own)
    "collide/dem/compiling.py": (5, [T + "test_dem_compiling.py"]),
    "collide/export/deck.py": (3, [T + "test_export_deck.py", T + "test_export_lammps.py"]),
    "collide/export/classes.py": (3, [T + "test_export_classes.py", T + "test_export_lammps.py"]),
    "collide/export/scene_deck.py": (4, [T + "test_export_deck.py", T + "test_export_lammps.py"]),
}
# new test files join the subset of the modules they test (``--tests-extra``)
EXTRA = {"test_mutation_laws.py": ("collide/_generated.py", "collide/ode.py", "collide/fast.py",
                                   "collide/collision.py", "collide/materials.py",
                                   "collide/scaling.py"),
         "test_mutation_dem.py": ("collide/_generated.py", "collide/dem/kernel.py",
                                  "collide/dem/neighbours.py", "collide/dem/simulate.py"),
         "test_mutation_export.py": ("collide/export/deck.py", "collide/export/classes.py",
                                     "collide/export/scene_deck.py", "collide/dem/simulate.py")}

# tests that compare _generated.py with its symbolic source: a mutant of the laws models a
# wrong law (derivation and generated code agreeing), so only behaviour may catch it
DESELECT = {"collide/_generated.py": [
    T + "test_symbolic.py::test_generated_module_is_current",
    T + "test_symbolic.py::test_generated_matches_symbolic_float64_and_jit"]}
# hand-written plausible bugs: (module, exact old text, new text, what)
HAND = [
    ("collide/dem/simulate.py", "m_eff = contact.effective_mass(m, m)", "m_eff = m",
     "mass in place of m_eff in the time step"),
    ("collide/dem/kernel.py", "kappa = _hertz_kappa(Y, nu, Y, nu, _effective_radius(ri, rj))",
     "kappa = _hertz_kappa(Y, nu, Y, nu, min(ri, rj))", "R_min in place of R_eff"),
    ("collide/materials.py", "m_eff = gen.effective_mass(m1, gen.sphere_mass(material_2.rho, r2))",
     "m_eff = gen.effective_mass(m1, gen.sphere_mass(material_1.rho, r2))",
     "material 1's density for sphere 2"),
    ("collide/materials.py",
     "kappa = gen.hertz_kappa(material_1.Y, material_1.nu, material_2.Y, material_2.nu, r_eff)",
     "kappa = gen.hertz_kappa(material_1.Y, material_1.nu, material_1.Y, material_2.nu, r_eff)",
     "Y of material 1 for both"),
    ("collide/dem/kernel.py", "lim2 = (0.5 * skin) ** 2", "lim2 = skin ** 2",
     "rebuild after a whole skin, not skin/2 (stale list)"),
    ("collide/export/scene_deck.py", "return tau_c / 50.0", "return tau_c / 5.0",
     "fallback step bound 10x too large"),
    ("collide/fast.py", "inside = flat <= piece[\"B\"]\n    out = np.empty_like(flat)",
     "inside = flat <= 10 * piece[\"B\"]\n    out = np.empty_like(flat)",
     "duration piece used beyond its range"),
]

# mutants judged equivalent (no observable behaviour changes) or unreachable, by hand,
# with the reason; excluded from the kill rate (docs/mutation.md lists them)
EQUIVALENT = {
    "ma8d04a": "np.empty(0) -> np.empty(1) in the _Rows record compiling.signatures builds "
               "for its numba type: typeof depends on dtype, ndim and layout, not on size",
    "m5e784c": "True -> False as the built flag of the closure's signature in compiling's "
               "cache check: numba types both as boolean (no literal there)",
    "m8e3348": "radius_1 dropped from the names in collision._pair's overflow branch: "
               "unreachable, materials.pair already raises an InputError naming the radius "
               "for every mass or kappa beyond float64 (it catches ArithmeticError)",
    "m776ae3": "y > ymax -> y >= ymax in build_cells' scan of the spheres' range: on "
               "equality ymax is set to the value it already has",
    "m857f70": "d2max > max_disp -> d2max >= max_disp in the serial closure's largest "
               "move since the build: on equality max_disp is set to the value it already has",
    "m7d5029": "solve() pads the batch to a power of two: (n+1).bit_length() only pads more",
    "m2efb56": "_max_rows is a cap on cell rows (4 N + 16): spheres beyond share the last "
               "row, which stays correct; 17 changes nothing observable",
    "ma13f07": "< vs <= at the list cut-off R_i + R_j + skin: a pair exactly at the cut has "
               "no force (r >= R_i + R_j) and is listed or not without effect",
    "m5c2b28": "dt > tau_c/20 vs dt >= tau_c/20: differs only at exact equality",
    "me1f9c3": "the clamp of the sphere's column only acts when x/cx rounds up to ncx; the "
               "searched columns (ncx-1, 0, 1) still hold every partner within the cut",
    "md68844": "b == B exactly: the tail and the last piece agree there to 4e-15 (force) "
               "and 1.1e-14 (geometric), relative",
    "m07d1b0": "the initial bad_i (-1 -> -2) is never reported: every failure status sets "
               "the pair or sphere it names",
    "mb6547d": "a[-1] -> a[-2] on the one saved row of SaveAt(t1=True): JAX clamps the "
               "index to the same row",
    "me0cb95": "unreachable: the fallback step of timestep_for runs only when collide.dem "
               "cannot be imported",
    # session 6 (docs/mutation.md)
    "m6e9445": "e2 > 0.5 vs >= 0.5 in ode._restitution: differs only at e^2 = 1/2 exactly, "
               "where both branches, 1 - loss/(1 + sqrt(e2)) and -v, are e to the solver's "
               "tolerance",
    "m1677f1": "ode.solve pads with size + n copies of b[0] instead of size - n: more "
               "independent lanes of the vmapped solve, the output cut to [:n]; the compiled "
               "shape (time) changes, results only by rounding (<= 4e-14 in tau_c, as between "
               "the real code's own bucket sizes 4 and 8)",
    "m86d0d1": "ncx >= 3 vs ncx > 3 in build_list's column: for ncx == 3 the columns searched "
               "are 0, 1, 2 either way (kx instead of (ix - 1 + kx) % 3); the same pairs are "
               "listed, only their order in a row (the rounding of a force sum) can change",
    "m289a5b": "the threaded loop's initial bad_i = -1 -> 1 (as mb748de in the serial one): "
               "the step loop runs at least once, also for nsteps = 0, and _outcome "
               "overwrites status, bad_i, bad_j and done at every step",
    "m3cfb7e": "the strips' merge tests res[t, 6] (a status, >= 0 always) for res[t, 5] (the "
               "failing sphere or -1): a strip without a move failure then copies -1 into "
               "mbad, so mbad < 0 still lets the next strip in; the first failing strip wins "
               "either way",
    "m502712": "unreachable: _pair's overflow branch needs pair() to return a non-finite or "
               "non-positive kappa or m_eff, and pair() raises for those itself "
               "(check.result; an ArithmeticError becomes NaN first)",
    # session 7
    "mbbd1d5": "_outcome's OK branch returns bad_i = 1 instead of -1: with status OK no "
               "caller reads bad_i (simulate.advance and initial_state name spheres only "
               "when status != OK; the capacity probe ignores it)",
    # session 8
    "m2cb8b8": "mbbd1d5 renamed (session 8's kernel comments moved it from line 524 to 533): "
               "_outcome's OK branch returns bad_i = 1 instead of -1; with status OK no "
               "caller reads bad_i",
    "m888574": "(m7cad0e before the _JIT edit moved it) the kick check without abs(vy): a non-finite y force needs a non-finite "
               "normal force fn, which makes the x force -fn nx + ... infinite or NaN too "
               "(fn * 0 is NaN for fn = inf), so vx is caught; a non-finite vy before the "
               "kick was refused by the previous step's move check or the state's "
               "validation",
    "mcc732b": "(m464da0 before the _JIT edit moved it) the onset test comp < (1 + 1e-6) xd dt -> <=: differs only when the "
               "compression equals that bound to the last bit, a set of measure zero that "
               "no step of a run reaches (the 1e-6 margin only absorbs the rounding of an "
               "onset at phi = 1)",
    # session 9 (the phases became separate compiled functions: a new draw of kernel mutants)
    "m0d6fd3": "_fma(h, a0, v) -> _fma(a0, h, v) in _finish's kick: fma rounds a * b + c once, "
               "and a * b = b * a exactly, so the two are the same bits",
    "m840ec5": "_drift passes kick_bad = True to _record instead of False: _record then sets "
               "its kick index, which _drift discards (it returns d2max, bad and why only)",
    # session 11 (_record folded into _drift: a new draw of kernel mutants)
    "m7066af": "_pairs' initial bad_i = -1 -> 1: _pairs sets bad_i together with status "
               "OVERLAP, and its callers (_outcome, the strips' merge) read bad_i only when "
               "the status is not OK",
    # session 12 (threads fuse the phases block by block; then Params.block: new draws)
    "m21061b": "the threaded merge's initial bj = -1 -> 1: bj is set together with st from a "
               "strip whose status is not OK, and _outcome reads it only then (as m7066af)",
}

SWAP_OPS = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
CMP_OPS = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
           ast.Eq: ast.NotEq, ast.NotEq: ast.Eq}
STRINGS = {"force": "geometric", "geometric": "force"}
# symmetric functions: swapping their arguments is an equivalent mutant
SYMMETRIC = {"isinstance", "getattr", "min", "max", "minimum", "maximum", "hypot",
             "effective_mass", "effective_radius",
             "_effective_radius"}
# compiler, cache and dataclass flags; the material table (data, not code)
NO_MUTATE_KEYWORDS = {"cache", "inline", "frozen", "eq", "kind", "maxsize", "fastmath", "copy",
                      "material", "exist_ok", "parents", "t1", "dense", "throw", "flip"}
NO_MUTATE_NAMES = {"__all__", "MATERIALS", "_ALIASES", "_PSS", "_KL", "_CRC", "_POLY"}


def _skip_nodes(tree):
    """Nodes never mutated: raise statements, f-strings, docstrings, __all__, imports."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Raise, ast.JoinedStr, ast.Import, ast.ImportFrom, ast.Assert)):
            skip.update(id(n) for n in ast.walk(node))
        if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.Module)) and node.body and \
                isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant):
            skip.update(id(n) for n in ast.walk(node.body[0]))
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "__all__"
                                                for t in node.targets):
            skip.update(id(n) for n in ast.walk(node))
        if isinstance(node, ast.Call) and getattr(node.func, "attr", "") in ("choice",):
            skip.update(id(n) for n in ast.walk(node))
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):  # njit/dataclass/cache flags
            for d in node.decorator_list:
                skip.update(id(n) for n in ast.walk(d))
        if isinstance(node, ast.arguments):  # API defaults
            for d in node.defaults + [d for d in node.kw_defaults if d is not None]:
                skip.update(id(n) for n in ast.walk(d))
        if isinstance(node, ast.keyword) and node.arg in NO_MUTATE_KEYWORDS:
            skip.update(id(n) for n in ast.walk(node))
        targets = node.targets if isinstance(node, ast.Assign) else (
            [node.target] if isinstance(node, ast.AnnAssign) else [])
        if any(getattr(t, "id", "") in NO_MUTATE_NAMES for t in targets):
            skip.update(id(n) for n in ast.walk(node))
    return skip


def _variants(node):
    """(operator, replacement node) pairs for one node."""
    out = []
    if isinstance(node, ast.BinOp):
        if type(node.op) in SWAP_OPS:
            out.append(("binop", ast.BinOp(node.left, SWAP_OPS[type(node.op)](), node.right)))
        if isinstance(node.op, (ast.Add, ast.Sub, ast.Mult)):
            out += [("drop", node.left), ("drop", node.right)]
        if isinstance(node.op, ast.Pow):
            out.append(("exp", ast.BinOp(node.left, ast.Pow(), ast.BinOp(
                node.right, ast.Sub(), ast.Constant(0.5)))))
    elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
        v = node.value
        out.append(("const", ast.Constant(v + 1 if isinstance(v, int) else v * 0.8)))
    elif isinstance(node, ast.Constant) and isinstance(node.value, bool):
        out.append(("bool", ast.Constant(not node.value)))
    elif isinstance(node, ast.Constant) and node.value in STRINGS:
        out.append(("str", ast.Constant(STRINGS[node.value])))
    elif isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in CMP_OPS:
        out.append(("cmp", ast.Compare(node.left, [CMP_OPS[type(node.ops[0])]()],
                                       node.comparators)))
    elif isinstance(node, ast.BoolOp):
        out.append(("bool", ast.BoolOp(ast.Or() if isinstance(node.op, ast.And) else ast.And(),
                                       node.values)))
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        out.append(("neg", node.operand))
    elif isinstance(node, ast.Call) and len(node.args) >= 2 and not node.keywords and \
            ast.dump(node.args[0]) != ast.dump(node.args[1]) and \
            getattr(node.func, "id", getattr(node.func, "attr", "")) not in SYMMETRIC and \
            not any(isinstance(a, ast.Constant) and isinstance(a.value, str)
                    for a in node.args[:2]) and \
            not isinstance(node.args[0], ast.Starred) and not isinstance(node.args[1], ast.Starred):
        out.append(("args", ast.Call(node.func, [node.args[1], node.args[0]] + node.args[2:], [])))
    elif isinstance(node, (ast.Assign, ast.AugAssign)) and not isinstance(
            getattr(node, "value", None), ast.Constant):
        out.append(("stmt", ast.Pass()))
    return out


def _offsets(src):
    starts, pos = [0], 0
    for line in src.splitlines(keepends=True):
        pos += len(line)
        starts.append(pos)
    return starts


def candidates(module):
    """All AST mutants of ``module``: dicts with the new source and a description."""
    src = (ROOT / module).read_text()
    tree = ast.parse(src)
    skip, lines, off = _skip_nodes(tree), src.splitlines(), _offsets(src)
    out = []
    for node in ast.walk(tree):
        if id(node) in skip or not hasattr(node, "end_lineno"):
            continue
        a = off[node.lineno - 1] + node.col_offset
        b = off[node.end_lineno - 1] + node.end_col_offset
        old = src[a:b]
        for op, new in _variants(node):
            text = ast.unparse(ast.fix_missing_locations(new))
            if isinstance(new, ast.expr):
                text = f"({text})"
            if text.strip("()") == old.strip("()"):
                continue
            try:
                ast.parse(src[:a] + text + src[b:])
            except SyntaxError:
                continue
            out.append({"module": module, "op": op, "line": node.lineno, "old": old,
                        "new": text, "source": src[:a] + text + src[b:],
                        "where": lines[node.lineno - 1].strip()})
    return out


def select():
    """The reproducible mutant list: per module a seeded round-robin draw over operators,
    then the hand-written mutants."""
    chosen = []
    for module, (count, _) in MODULES.items():
        rng = random.Random(f"collide-mut-{module}")
        by_op = {}
        for c in candidates(module):
            by_op.setdefault(c["op"], []).append(c)
        for pool in by_op.values():
            rng.shuffle(pool)
        ops = sorted(by_op)
        picked = []
        while len(picked) < count and any(by_op.values()):
            for op in ops:
                if by_op[op] and len(picked) < count:
                    picked.append(by_op[op].pop())
        chosen += sorted(picked, key=lambda c: (c["line"], c["op"]))
    # interleave the modules, so that a run cut short still covers every module
    by_module = {}
    for c in chosen:
        by_module.setdefault(c["module"], []).append(c)
    chosen = [c for group in zip_longest(*by_module.values()) for c in group if c is not None]
    hand = []
    for module, old, new, what in HAND:
        src = (ROOT / module).read_text()
        if old == new or src.count(old) != 1:
            continue
        hand.append({"module": module, "op": "hand", "line": src[:src.index(old)].count("\n") + 1,
                       "old": old, "new": new, "source": src.replace(old, new), "where": what})
    chosen = hand + chosen  # the named bugs first
    for c in chosen:  # stable ids: a change elsewhere does not rename a mutant
        key = f"{c['module']}:{c['line']}:{c['op']}:{c['old']}:{c['new']}"
        c["id"] = "m" + hashlib.sha1(key.encode()).hexdigest()[:6]
    return chosen


def _tree(slot):
    """A fresh unmutated copy of collide/ and tests/ at the slot's fixed path (mtimes kept);
    the tests run there, so that ``collide`` is the copy, not the installed worktree."""
    base = WORK / f"w{slot}"
    if base.exists():
        shutil.rmtree(base)
    for sub in ("collide", "tests"):
        shutil.copytree(ROOT / sub, base / sub, copy_function=shutil.copy2,
                        ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    shutil.copy2(ROOT / "pyproject.toml", base / "pyproject.toml")
    return base


def _env(base, cache):
    # JAX's persistent cache is keyed by the compiled program, so it never serves a stale one
    env = dict(os.environ, PYTHONPATH=str(base), NUMBA_CACHE_DIR=str(cache),
               PYTHONDONTWRITEBYTECODE="1", JAX_PLATFORMS="cpu",
               JAX_COMPILATION_CACHE_DIR=str(WORK / "jax-cache"),
               JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS="0",
               JAX_PERSISTENT_CACHE_MIN_ENTRY_SIZE_BYTES="0")
    return env


def _pytest(base, cache, tests, timeout, deselect=()):
    cmd = ["nice", "-n", "10", sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
           "--no-header", "-o", "addopts=", *tests] + [f"--deselect={d}" for d in deselect]
    t0 = time.time()
    try:
        p = subprocess.run(cmd, cwd=base, env=_env(base, cache), capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.time() - t0, ""
    tail = (p.stdout + p.stderr)[-1500:]
    if p.returncode == 0:
        return "survived", time.time() - t0, tail
    if p.returncode == 1 or p.returncode < 0:  # a test failed, or the run crashed (signal)
        return "killed", time.time() - t0, tail
    return "incompetent", time.time() - t0, tail


def _warm(slot, tests_extra):
    """Warm a numba cache on the unmutated tree at the slot's path (kept between runs,
    keyed by the sources it was built from)."""
    base = _tree(slot)
    cache = WORK / f"cache-w{slot}"
    stamp = hashlib.sha1("".join(
        f"{p}:{p.stat().st_mtime_ns}:{p.stat().st_size}\n"
        for p in sorted((ROOT / "collide").rglob("*.py"))).encode()).hexdigest()
    if (cache / "stamp").exists() and (cache / "stamp").read_text() == stamp:
        return cache
    where = subprocess.run([sys.executable, "-c", "import collide; print(collide.__file__)"],
                           cwd=base, env=_env(base, cache), capture_output=True, text=True)
    if not where.stdout.startswith(str(base)):
        raise SystemExit("the tests would not import the mutated copy: "
                         f"{where.stdout}{where.stderr}")
    if cache.exists():
        shutil.rmtree(cache)
    status, secs, tail = _pytest(base, cache, [T + "test_dem_collision.py", T + "test_dem_run.py"],
                                 1800)
    if status != "survived":
        raise SystemExit(f"unmutated tree fails its tests ({status}):\n{tail}")
    (cache / "stamp").write_text(stamp)
    return cache


def run_one(m, slot, warm, tests_extra, timeout):
    base = _tree(slot)
    (base / m["module"]).write_text(m["source"])
    cache = Path(tempfile.mkdtemp(prefix=f"nc-{m['id']}-", dir=WORK))
    if m["module"] not in NUMBA_MODULES:
        shutil.rmtree(cache)
        shutil.copytree(warm[slot], cache)
    tests = MODULES[m["module"]][1]
    extra = sorted(t for t in tests_extra if m["module"] in EXTRA.get(Path(t).name, tuple(MODULES)))
    # stages: the cheap first file alone (most mutants die there, and the heavy imports of
    # the others are never paid), then the rest, then (for a survivor) the new tests, so
    # that one pass gives the kill rate before and after them
    secs, before = 0.0, None
    for stage in (tests[:1], tests[1:], extra):
        if not stage:
            continue
        if stage is extra:
            before = status
        status, more, tail = _pytest(base, cache, stage, timeout - secs,
                                     DESELECT.get(m["module"], ()))
        secs += more
        if status != "survived":
            break
    shutil.rmtree(cache, ignore_errors=True)
    out = {"status": status, "seconds": round(secs, 1), "tail": tail[-600:],
           "tests": "+".join(extra) or "base"}
    if before is not None:
        out["before"] = before
    return out



def _load():
    return json.loads(OUT.read_text()) if OUT.exists() else {}


def _save(results):
    tmp = OUT.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(results, indent=1, sort_keys=True))
    os.replace(tmp, OUT)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cmd", choices=["list", "run", "report"])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=300.0, help="per mutant [s]")
    ap.add_argument("--only", default="all", help="all | survived | pending | ids m001,m002")
    ap.add_argument("--module", default=None, help="only mutants of this module")
    ap.add_argument("--tests-extra", default="", help="glob of extra test files to add")
    args = ap.parse_args(argv)
    mutants = select()
    if args.module:
        mutants = [m for m in mutants if m["module"] == args.module]
    results = _load()
    if args.cmd == "list":
        for m in mutants:
            print(f"{m['id']} {m['module']}:{m['line']} [{m['op']}] {m['old']!r} -> {m['new']!r}")
        print(f"{len(mutants)} mutants")
        return
    if args.cmd == "report":
        return report(mutants, results)
    extra = sorted(glob.glob(str(ROOT / args.tests_extra))) if args.tests_extra else []
    extra = [str(Path(e).relative_to(ROOT)) for e in extra]
    if args.only == "survived":
        todo = [m for m in mutants if results.get(m["id"], {}).get("status") == "survived"]
    elif args.only == "pending":
        todo = [m for m in mutants if m["id"] not in results]
    elif args.only == "pending+survived":
        todo = [m for m in mutants if m["id"] not in results
                or (results[m["id"]]["status"] == "survived" and extra
                    and results[m["id"]].get("tests") == "base")]
    elif args.only == "all":
        todo = mutants
    else:
        ids = set(args.only.split(","))
        todo = [m for m in mutants if m["id"] in ids]
    WORK.mkdir(parents=True, exist_ok=True)
    print(f"warming numba caches for {args.jobs} slots ...", flush=True)
    with ThreadPoolExecutor(args.jobs) as pool:
        warm = dict(zip(range(args.jobs), pool.map(lambda s: _warm(s, extra), range(args.jobs))))
    free = list(range(args.jobs))

    def task(m):
        slot = free.pop()
        try:
            return m, run_one(m, slot, warm, extra, args.timeout)
        finally:
            free.append(slot)

    with ThreadPoolExecutor(args.jobs) as pool:
        for k, (m, res) in enumerate(pool.map(task, todo), 1):
            prev = results.get(m["id"], {})
            res.update(module=m["module"], line=m["line"], op=m["op"], old=m["old"], new=m["new"])
            if prev.get("status") and prev.get("tests") != res["tests"] and "before" not in res:
                res["before"] = prev.get("before", prev["status"])
            results[m["id"]] = res
            _save(results)
            print(f"[{k}/{len(todo)}] {m['id']} {m['module']}:{m['line']} [{m['op']}] "
                  f"{res['status']} ({res['seconds']} s)", flush=True)
    report(mutants, results)


def report(mutants, results):
    rows, counts = [], {}
    for m in mutants:
        r = results.get(m["id"])
        if r is None:
            continue
        st = _status(m, r)
        counts[st] = counts.get(st, 0) + 1
        if st in ("survived", "timeout", "incompetent", "equivalent"):
            why = EQUIVALENT.get(m["id"], "") if st == "equivalent" else ""
            rows.append(f"| {m['id']} | {st} | {m['module']}:{m['line']} | {m['op']} | "
                        f"`{_short(m['old'])}` -> `{_short(m['new'])}` | {why} |")
    before = {}
    for m in mutants:
        r = results.get(m["id"])
        if r is not None:
            st = _status(m, dict(r, status=r.get("before", r["status"])))
            before[st] = before.get(st, 0) + 1
    mb = sum(v for k, v in before.items() if k in ("killed", "survived", "timeout"))
    if mb:
        kb = before.get("killed", 0) + before.get("timeout", 0)
        print(f"before the new tests: {kb}/{mb} = {100 * kb / mb:.1f} %  {json.dumps(before)}")
    meaningful = sum(v for k, v in counts.items() if k in ("killed", "survived", "timeout"))
    kill = counts.get("killed", 0) + counts.get("timeout", 0)
    print(json.dumps(counts, sort_keys=True))
    if meaningful:
        print(f"kill rate {kill}/{meaningful} = {100 * kill / meaningful:.1f} % "
              "(timeouts count as killed; equivalent and incompetent excluded)")
    print("| id | status | where | op | mutation | why equivalent |\n|---|---|---|---|---|---|")
    print("\n".join(rows))


def _status(m, r):
    st = r["status"]
    if st == "survived" and m["id"] in EQUIVALENT:
        return "equivalent"
    tail = r.get("tail", "")
    if st == "incompetent" and ("Fatal Python error" in tail or "Segmentation fault" in tail
                                or re.search(r"\(total: \d+\)\s*$", tail)):
        return "killed"  # the tests crashed (a segfault in the compiled kernel)
    return st


def _short(text, n=70):
    text = " ".join(text.split()).replace("|", "\\|")
    return text if len(text) <= n else text[: n - 3] + "..."


if __name__ == "__main__":
    main()

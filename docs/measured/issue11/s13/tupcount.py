import collections, sys
from numba.core import ir, types
from collide.dem import chute_scene, initial_state
from collide.dem import kernel as K
st = initial_state(chute_scene())
import gc, numba
disps = [o for o in gc.get_objects() if isinstance(o, numba.core.registry.CPUDispatcher)]
for d in disps:
    for sig, cres in d.overloads.items():
        ta = cres.type_annotation
        if ta is None: continue
        blocks, tm = ta.blocks, ta.typemap
        cnt = collections.Counter(); n_assign = 0
        for blk in blocks.values():
            for stmt in blk.body:
                if isinstance(stmt, ir.Assign):
                    n_assign += 1
                    t = tm.get(stmt.target.name)
                    if isinstance(t, types.BaseTuple):
                        narr = sum(isinstance(x, types.Array) for x in t.types)
                        if narr >= 3:
                            v = stmt.value
                            kind = type(v).__name__ + (":" + v.op if isinstance(v, ir.Expr) else "")
                            cnt[(narr, kind)] += 1
        if cnt:
            print(d.py_func.__qualname__, "assigns", n_assign, dict(cnt))

import time, sys
from collide.dem import chute_scene, initial_state, advance, suggest_timestep
from collide.dem import kernel as K, neighbours as NB
s = chute_scene()
t0 = time.perf_counter()
st = initial_state(s); advance(s, st, 1, suggest_timestep(s))
print("first step", time.perf_counter() - t0)
fn = K.make_advance(True, True, True, 1)
disps = [("wrapper", fn), ("_advance_serial", getattr(K, "_advance_serial")), ("_rebuild", K._rebuild), ("build_list", NB.build_list), ("build_cells", NB.build_cells), ("_drift", K._drift), ("_entries", K._entries)]
for name, d in disps:
    try:
        for sig in d.signatures:
            md = d.get_metadata(sig)
            pt = md["pipeline_times"]["nopython"]
            tot = sum(v.run for v in pt.values())
            top = sorted(pt.items(), key=lambda kv: -kv[1].run)[:6]
            print(f"{name}: {tot:.2f} s;", ", ".join(f"{k.split('_',1)[1] if k[0].isdigit() else k}={v.run:.2f}" for k, v in top))
    except Exception as e:
        print(name, "n/a", type(e).__name__, e)

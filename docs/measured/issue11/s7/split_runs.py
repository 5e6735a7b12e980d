"""Is a run split into calls the same run, bit for bit? (issue 11, session 7)

A dense 120-sphere flow (1.5 m chute, 1 s after release: 40-80 contacts) stepped 6000
steps in one call and in 24 calls of 250, serial and on 2 threads; prints the number of
array entries of the State that differ. From the repository root, with another checkout
on PYTHONPATH to test that one::

    PYTHONPATH=. NUMBA_CACHE_DIR=$(mktemp -d) python docs/measured/issue11/s7/split_runs.py
"""
import dataclasses

import numpy as np

from collide.dem import State, advance, chute_scene, initial_state, suggest_timestep

s = chute_scene(n_particles=120, length=1.5, seed=2)
dt = suggest_timestep(s)
st = advance(s, initial_state(s), 100000, dt)
s = s.replace(positions=st.positions, velocities=st.velocities, spins=st.spins)
st = advance(s, initial_state(s), 50, dt)
for threads in (1, 2):
    one = advance(s, st, 6000, dt, threads=threads)
    b = st
    for _ in range(24):
        b = advance(s, b, 250, dt, threads=threads)
    d = {f.name: int((getattr(one, f.name) != getattr(b, f.name)).sum())
         for f in dataclasses.fields(State) if np.ndim(getattr(one, f.name))}
    print("threads", threads, {k: v for k, v in d.items() if v} or "bit-identical")

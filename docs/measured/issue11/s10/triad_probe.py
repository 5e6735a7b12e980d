"""The machine's two cores, without the old triad's trap (issue 11, session 10).

    python docs/measured/issue11/s10/triad_probe.py

(1) A triad whose two-thread form calls the same compiled range loop as the one-core form
(no unsigned bounds: both sides carry the same wraparound checks, so both are equally
unvectorized); (2) a compute-bound loop (a chain of square roots) on one thread, then the
same work on each of two threads: the speed-up of two threads doing twice the work.
"""
import numba, numpy as np, time
@numba.njit
def tri_range(a,b,c,lo,hi,reps):
    for _ in range(reps):
        for i in range(lo,hi):
            a[i]=b[i]+1.5*c[i]
@numba.njit(parallel=True)
def two_calls(a,b,c,reps):
    n=a.size
    for t in numba.prange(2):
        tri_range(a,b,c,t*n//2,(t+1)*n//2,reps)
@numba.njit
def comp(x, reps):
    s=0.0
    for k in range(reps):
        s=np.sqrt(s+x+k)
    return s
@numba.njit(parallel=True)
def comp2(x, reps):
    out=np.zeros(2)
    for t in numba.prange(2):
        out[t]=comp(x+t, reps)
    return out
for n in (256_000, 4_000_000):
    a,b,c=np.zeros(n),np.ones(n),np.ones(n); reps=max(1,int(2e8//n))
    tri_range(a,b,c,0,n,1); two_calls(a,b,c,1)
    s,t2=[],[]
    for _ in range(5):
        t=time.perf_counter(); tri_range(a,b,c,0,n,reps); s.append(24e-9*n*reps/(time.perf_counter()-t))
        t=time.perf_counter(); two_calls(a,b,c,reps); t2.append(24e-9*n*reps/(time.perf_counter()-t))
    print(24*n/1e6,"MB serial %.1f two threads (opaque calls) %.1f GB/s"%(np.median(s),np.median(t2)))
comp(1.0,10); comp2(1.0,10)
R=50_000_000
for _ in range(3):
    t=time.perf_counter(); comp(1.0,R); t1=time.perf_counter()-t
    t=time.perf_counter(); comp2(1.0,R); t2=time.perf_counter()-t
    print("compute-bound: one thread %.3f s, two threads (2x the work) %.3f s -> speedup %.2f"%(t1,t2,2*t1/t2))

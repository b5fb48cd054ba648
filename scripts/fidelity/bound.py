import os, sys; sys.path.insert(0, os.path.dirname(__file__))
from st import *
import bisect
R='experiments/results/'; O='target/other-seeds/'; S=sys.argv[1].rstrip('/') + '/' if len(sys.argv) > 1 else sys.exit('usage: bound.py SCRATCH_RUNS (folders BIG-e1-sS, BIG2-e1-sS, G2-e1-sS, docs/fidelity.md 10.2)')
def pmax(xs, ys, k):
    sx = sorted(xs)
    def F(y):
        lo = bisect.bisect_left(sx, y); hi = bisect.bisect_right(sx, y); return (lo + 0.5*(hi-lo))/len(sx)
    return sum(1 - F(y)**k for y in ys)/len(ys)
for s, base in [('2026', R), ('1', O+'seed-1/')]:
    for gw, big, e1dir in [('1 m', 'BIG', base+'e1-prior-knowledge/'), ('2 m', 'BIG2', S+f'G2-e1-s{s}/')]:
        e1 = load(e1dir+'trials.csv'); b = load(S+f'{big}-e1-s{s}/trials.csv')
        Y = rank(e1,'no-knowledge',1); X = rank(e1,'prior',1)
        E = rank(b,'no-knowledge',1)  # blind walker's first arrival 0.1 m inside R3
        EP = rank(b,'prior',1)
        print(f"seed {s}, gateway {gw}: blind median {med(Y):.0f}, prior median {med(X):.0f}, A(prior>blind) {a12(X,Y):.3f}; first entry into R3 (blind) median {med(E):.0f} (knower {med(EP):.0f})")
        print(f"   bound: A(entry > blind) = {a12(E,Y):.3f}; P(max of 10 entries > blind) = {pmax(E,Y,10):.3f}; of 20 {pmax(E,Y,20):.3f}; of 40 {pmax(E,Y,40):.3f}")

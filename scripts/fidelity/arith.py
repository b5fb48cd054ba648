import os, sys; sys.path.insert(0, os.path.dirname(__file__))
from st import *
R='experiments/results/'
O='target/other-seeds/'
for tag, base in [('2026', R), ('1', O+'seed-1/'), ('2', O+'seed-2/')]:
    e1 = load(base+'e1-prior-knowledge/trials.csv'); e4 = load(base+'e4-learning-swarms/trials.csv'); e6 = load(base+'e6-prior-vs-learned/trials.csv')
    X = rank(e1,'prior',1); Y = rank(e1,'no-knowledge',1); S = rank(e4,'single',1)
    L10 = rank(e4,'swarm-10','last'); P10 = rank(e6,'prior-10','last'); Ld10 = rank(e6,'learned-10','last')
    print(f"seed {tag}: e1 A(prior>none)={a12(X,Y):.3f} med prior {med(X):.0f} none {med(Y):.0f}; e4 single med {med(S):.0f}")
    print(f"  e4 single vs e1 none: A(single>none)={a12(S,Y):.3f} two-sided p={2*min(mwu_less(S,Y),mwu_less(Y,S)):.3f}")
    # slowest of 10 prior draws vs none, exact from the empirical F
    import bisect
    sx = sorted(X); n = len(sx)
    def Fx(y, xs=sx):
        lo = bisect.bisect_left(xs, y); hi = bisect.bisect_right(xs, y); return (lo + 0.5*(hi-lo))/len(xs)
    pm = sum(1 - Fx(y)**10 for y in Y)/len(Y)
    pm_s = sum(1 - Fx(y)**10 for y in S)/len(S)
    print(f"  P(max of 10 e1-prior > e1 none) = {pm:.3f}; > e4 single = {pm_s:.3f}; e4 A(last10>single)={a12(L10,S):.3f}; e6 prior-10 last vs e4 single A={a12(P10,S):.3f} (med {med(P10):.0f}); e6 learned-10 last vs single {a12(Ld10,S):.3f}")
    # scale prior times by c so that A(cX > Y) = 0.066 (the study's)
    lo, hi = 1e-4, 1.0
    for _ in range(60):
        c = (lo*hi)**0.5
        if a12([c*x for x in X], Y) > 0.066: hi = c
        else: lo = c
    cx = sorted(c*x for x in X)
    pmc = sum(1 - Fx(y, cx)**10 for y in Y)/len(Y)
    print(f"  scaled: c={c:.3f} (prior median {med(cx):.0f} s): A(cX>Y)={a12(cx,Y):.3f}; P(max10 cX > Y)={pmc:.3f}; P(max40 cX>Y)={sum(1-Fx(y,cx)**40 for y in Y)/len(Y):.3f}")
    # what A(single prior vs none) would make max-of-10 A = 0.234?
    lo, hi = 1e-4, 1.0
    for _ in range(60):
        c2 = (lo*hi)**0.5
        xs2 = sorted(c2*x for x in X)
        if sum(1 - Fx(y, xs2)**10 for y in Y)/len(Y) > 0.234: hi = c2
        else: lo = c2
    xs2 = sorted(c2*x for x in X)
    print(f"  for P(max10 > none) = 0.234 the prior times need c={c2:.3f}: single A(prior>none)={a12(xs2,Y):.3f}, prior median {med(xs2):.0f} s")

import os, sys; sys.path.insert(0, os.path.dirname(__file__))
from st import *
import csv, collections
R='experiments/results/'; O='target/other-seeds/'
def robots(path):
    d = collections.defaultdict(lambda: collections.defaultdict(list))
    for r in csv.DictReader(open(path)):
        l = float(r['learning_time']) if r['learning_time'] else None
        d[r['condition']][int(r['trial'])].append((float(r['search_time']), l))
    return d
def scaled(d, cond, c):
    """each robot that knew before it found: s' = l + c (s - l); else unchanged. -> per trial sorted s', sorted l"""
    out = []
    for t in sorted(d[cond]):
        ss = sorted((l + c*(s-l)) if (l is not None and l < s) else s for s, l in d[cond][t])
        ls = sorted(l for s, l in d[cond][t] if l is not None)
        out.append((ss, ls))
    return out
for tag, base in [('2026', R), ('1', O+'seed-1/')]:
    d = robots(base+'e4-learning-swarms/trials.csv')
    single = [s for t in sorted(d['single']) for s, l in d['single'][t]]
    print(f"seed {tag}")
    for c in (1.0, 0.5, 0.3, 0.2, 0.1):
        sw = {k: scaled(d, f'swarm-{k}', c) for k in (10,20,40)}
        last = {k: [x[0][-1] for x in v] for k, v in sw.items()}
        mid = {k: [x[0][k//2-1] for x in v] for k, v in sw.items()}
        def r_last(k):
            v = sw[k]; xs = [x[1][-1] if len(x[1]) == k else float('nan') for x in v]; ys = [x[0][-1] for x in v]
            pr = [(a,b) for a,b in zip(xs,ys) if a == a]
            return pearson([a for a,b in pr],[b for a,b in pr])[0]
        print(f"  c={c}: A(last10>single) {a12(last[10],single):.3f}; P(last20>last10) {a12(last[20],last[10]):.3f}; P(last40>last20) {a12(last[40],last[20]):.3f}; P(last40>last10) {a12(last[40],last[10]):.3f}; mid P(20>10) {a12(mid[20],mid[10]):.3f} P(40>20) {a12(mid[40],mid[20]):.3f}; r last rank 10/20/40 {r_last(10):.2f}/{r_last(20):.2f}/{r_last(40):.2f}; last medians {med(last[10]):.0f}/{med(last[20]):.0f}/{med(last[40]):.0f}")

import os, sys; sys.path.insert(0, os.path.dirname(__file__))
from st import *
import random
R='experiments/results/'
O='target/other-seeds/'
def shuffled_last(d, cond, rng):
    # pool every robot's search time of the condition, redeal them into trials at random
    pool = [x for t in d[cond].values() for x in t['s']]; rng.shuffle(pool)
    n = len(next(iter(d[cond].values()))['s'])
    return [max(pool[i*n:(i+1)*n]) for i in range(len(pool)//n)]
for tag, base in [('2026', R), ('1', O+'seed-1/')]:
    e4 = load(base+'e4-learning-swarms/trials.csv')
    L = {k: rank(e4, f'swarm-{k}', 'last') for k in (10,20,40)}
    rng = random.Random(7)
    out = []
    for a,b,iid in [(10,20,2/3),(20,40,2/3),(10,40,0.8)]:
        sh = [a12(shuffled_last(e4,f'swarm-{b}',rng), shuffled_last(e4,f'swarm-{a}',rng)) for _ in range(20)]
        out.append(f"P(last{b} > last{a}) = {a12(L[b],L[a]):.3f} (iid order statistics {iid:.3f}; robots redealt across trials {sum(sh)/len(sh):.3f})")
    print(tag, *out, sep='\n  ')
    # within-trial dependence: correlation of first and last finder, log scale
    for k in (10,20,40):
        f = rank(e4,f'swarm-{k}',1); l = rank(e4,f'swarm-{k}','last'); m = rank(e4,f'swarm-{k}','mid')
        lf=[math.log(x) for x in f]; ll=[math.log(x) for x in l]; lm=[math.log(x) for x in m]
        print(f"  swarm-{k}: r(log first, log last) = {pearson(lf,ll)[0]:.2f}, r(log mid, log last) = {pearson(lm,ll)[0]:.2f}; last median {med(l):.0f}, last learner median {med(rank(e4,f'swarm-{k}','last','l')):.0f}")

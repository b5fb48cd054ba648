import csv, math, collections, random
def load(path, maxtrial=None):
    """-> {cond: {trial: {'s': sorted search times, 'l': sorted learning times}}}"""
    d = collections.defaultdict(lambda: collections.defaultdict(lambda: {'s': [], 'l': []}))
    for r in csv.DictReader(open(path)):
        t = int(r['trial'])
        if maxtrial is not None and t >= maxtrial: continue
        c = d[r['condition']][t]
        c['s'].append(float(r['search_time']))
        if r['learning_time']: c['l'].append(float(r['learning_time']))
    for cond in d.values():
        for tr in cond.values(): tr['s'].sort(); tr['l'].sort()
    return d
def rank(d, cond, k, key='s'):
    """k: 1-based rank, or 'last', 'mid'"""
    out = []
    for t in sorted(d[cond]):
        v = d[cond][t][key]
        n = len(v)
        i = n - 1 if k == 'last' else (n // 2 - 1 if k == 'mid' else k - 1)
        out.append(v[i])
    return out
def a12(a, b):
    """P(a > b) + 0.5 P(a == b)"""
    sb = sorted(b); n = len(sb)
    import bisect
    tot = 0.0
    for x in a:
        lo = bisect.bisect_left(sb, x); hi = bisect.bisect_right(sb, x)
        tot += lo + 0.5 * (hi - lo)
    return tot / (len(a) * n)
def mwu_less(a, b):
    """one-sided p that a is stochastically less than b (normal approx, tie-corrected)"""
    n1, n2 = len(a), len(b)
    allv = sorted([(x, 0) for x in a] + [(x, 1) for x in b])
    ranks = [0.0] * len(allv); i = 0; ties = 0.0
    while i < len(allv):
        j = i
        while j + 1 < len(allv) and allv[j + 1][0] == allv[i][0]: j += 1
        r = (i + j) / 2 + 1
        for k in range(i, j + 1): ranks[k] = r
        t = j - i + 1; ties += t ** 3 - t; i = j + 1
    r1 = sum(r for r, (x, g) in zip(ranks, allv) if g == 0)
    u1 = r1 - n1 * (n1 + 1) / 2
    mu = n1 * n2 / 2; N = n1 + n2
    sd = math.sqrt(n1 * n2 / 12 * ((N + 1) - ties / (N * (N - 1))))
    z = (u1 - mu + 0.5) / sd
    return 0.5 * math.erfc(-z / math.sqrt(2))
def med(v):
    s = sorted(v); n = len(s); return (s[n // 2] + s[(n - 1) // 2]) / 2
def pearson(x, y):
    n = len(x); mx = sum(x) / n; my = sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y)); sxx = sum((a - mx) ** 2 for a in x); syy = sum((b - my) ** 2 for b in y)
    r = sxy / math.sqrt(sxx * syy); t = r * math.sqrt((n - 2) / (1 - r * r))
    # two-sided p via normal approx of t (n large)
    p = math.erfc(abs(t) / math.sqrt(2))
    return r, p

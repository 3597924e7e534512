"""Reference values for tests/it/stats.rs (the statistics module, SPEC §7).

Regenerate with:  python3 experiments/stats_reference/reference.py
Produced with Python 3.11.7, numpy 2.4.6, SciPy 1.17.1, statsmodels 0.15.0
(`pip install scipy statsmodels numpy`). Every number is printed with repr(), i.e. enough
digits to round-trip an f64; the tests paste them and cite the call that produced them.
"""

import math
import warnings

import numpy as np
import scipy
import statsmodels
from scipy import stats
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.proportion import proportion_confint

print(f"numpy {np.__version__}, scipy {scipy.__version__}, statsmodels {statsmodels.__version__}")


def show(label, *values):
    print(f"{label}: " + ", ".join(repr(float(v)) for v in values))


# --- descriptive -------------------------------------------------------------------------
ODD = [3.1, -0.4, 2.7, 8.9, 1.5, 0.0, 4.2]  # n = 7, trim floor(7/4) = 1 each end
EVEN = [0.12, 0.95, 0.33, 0.71, 0.5, 0.88, 0.05, 0.64, 0.27, 0.99]  # n = 10, trim 2
for name, x in [("ODD", ODD), ("EVEN", EVEN)]:
    show(f"{name} mean/median/trim_mean(.25)/std(ddof=1)", np.mean(x), np.median(x), stats.trim_mean(x, 0.25), np.std(x, ddof=1))
    show(f"{name} np.quantile(x, [0, .025, .25, .5, .9, .975, 1])", *np.quantile(x, [0, 0.025, 0.25, 0.5, 0.9, 0.975, 1]))
for x in ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 100.0], [5.0, 1.0, 2.0, 3.0, 100.0]):
    show(f"trim_mean({x}, 0.25)", stats.trim_mean(x, 0.25))

# --- Wilson ------------------------------------------------------------------------------
for k, n, alpha in [(0, 10, 0.05), (3, 10, 0.05), (10, 10, 0.05), (1, 32, 0.05), (17, 32, 0.05), (32, 32, 0.05), (5, 7, 0.10)]:
    show(f"proportion_confint({k}, {n}, alpha={alpha}, method='wilson')", *proportion_confint(k, n, alpha=alpha, method="wilson"))

# --- Welch -------------------------------------------------------------------------------
WA = [0.82, 0.91, 0.77, 0.95, 0.88, 0.69, 0.93, 0.85]  # n = 8, small spread
WB = [0.61, 0.95, 0.42, 0.88, 0.73, 0.30, 0.99, 0.55, 0.67, 0.81, 0.49, 0.90, 0.58]  # n = 13, large spread
r = stats.ttest_ind(WA, WB, equal_var=False)
show("ttest_ind(WA, WB, equal_var=False) t/df/p", r.statistic, r.df, r.pvalue)
WC = [10.2, 11.9, 10.8, 12.4, 11.1]
WD = [7.1, 6.4, 8.0, 7.7, 6.9, 7.3, 6.1, 7.9, 6.6, 7.5, 8.2]
r = stats.ttest_ind(WC, WD, equal_var=False)
show("ttest_ind(WC, WD, equal_var=False) t/df/p", r.statistic, r.df, r.pvalue)
with warnings.catch_warnings():
    # SciPy warns about "catastrophic cancellation" for the constant sample; its variance is 0.
    warnings.simplefilter("ignore", RuntimeWarning)
    r = stats.ttest_ind([1.0, 1.0, 1.0, 1.0], WB, equal_var=False)
show("ttest_ind([1,1,1,1], WB, equal_var=False) t/df/p", r.statistic, r.df, r.pvalue)

# --- Mann-Whitney ------------------------------------------------------------------------
def mwu(label, a, b):
    r = stats.mannwhitneyu(a, b, alternative="two-sided")
    ra = stats.mannwhitneyu(a, b, alternative="two-sided", method="asymptotic")
    re = stats.mannwhitneyu(a, b, alternative="two-sided", method="exact")
    show(f"mannwhitneyu({label}) auto U1/p, asymptotic p, exact p", r.statistic, r.pvalue, ra.pvalue, re.pvalue)


MA = [1.2, 3.4, 0.5, 2.2, 5.1]
MB = [4.4, 6.3, 7.0, 5.5, 8.1, 6.9]
mwu("MA, MB", MA, MB)  # exact, small p
MC = [0.31, 0.77, 0.12, 0.58, 0.93, 0.45]
MD = [0.64, 0.22, 0.81, 0.39, 0.05, 0.70, 0.51]
mwu("MC, MD", MC, MD)  # exact, large p
ME = [2.5, 9.75, 4.0, 7.25, 11.5, 0.75, 6.0, 3.25]  # n = 8: still exact against 20
MF = [1.0, 1.5, 2.0, 3.0, 3.5, 4.5, 5.0, 5.5, 6.5, 7.0, 8.0, 8.5, 9.0, 10.0, 10.5, 11.0, 12.0, 12.5, 13.0, 14.0]
mwu("ME, MF", ME, MF)
MG = [0.9, 1.0, 1.0, 0.8, 1.0, 0.7, 1.0, 0.9, 1.0, 0.6]  # ties -> normal approximation
MH = [0.5, 0.7, 0.6, 0.9, 0.4, 0.7, 0.8, 0.5, 1.0, 0.6, 0.3, 0.7]
mwu("MG, MH", MG, MH)
MI = [3.0, 1.0, 2.0, 2.0, 5.0]  # small but tied -> normal approximation
MJ = [4.0, 6.0, 5.0, 7.0, 6.0, 8.0]
mwu("MI, MJ", MI, MJ)
rng = np.random.default_rng(20240517)
MK = [round(float(v), 6) for v in rng.normal(0.0, 1.0, 30)]
ML = [round(float(v), 6) for v in rng.normal(0.6, 1.0, 25)]
assert len(set(MK + ML)) == 55, "MK/ML must have no ties"
print("MK =", MK)
print("ML =", ML)
mwu("MK, ML", MK, ML)  # large, no ties -> normal approximation
mwu("[1,2,3], [1.5,2.5]", [1.0, 2.0, 3.0], [1.5, 2.5])  # U = mn/2 -> p = 1
mwu("[all 0.5] x5, x4", [0.5] * 5, [0.5] * 4)
mwu("range(8), range(8, 28)", [float(v) for v in range(8)], [float(v) for v in range(8, 28)])  # p = 2/C(28, 8)
show("2/C(28, 8)", 2 / math.comb(28, 8))

# --- effect sizes (hand example; closed forms checked against numpy/scipy) ----------------
HA, HB = [2.0, 4.0, 6.0], [1.0, 2.0, 3.0, 4.0, 5.0]
sp = math.sqrt((np.sum((np.array(HA) - np.mean(HA)) ** 2) + np.sum((np.array(HB) - np.mean(HB)) ** 2)) / (len(HA) + len(HB) - 2))
g = (1 - 3 / (4 * (len(HA) + len(HB)) - 9)) * (np.mean(HA) - np.mean(HB)) / sp
show("hedges g(HA, HB) numerically, closed form 20/(23*sqrt(3))", g, 20 / (23 * math.sqrt(3)))
u1 = stats.mannwhitneyu(HA, HB).statistic
show("U1(HA, HB), rank-biserial 2*U1/(n1 n2) - 1", u1, 2 * u1 / (len(HA) * len(HB)) - 1)

# --- Holm --------------------------------------------------------------------------------
for p in ([0.01, 0.04, 0.03, 0.005, 0.20], [0.3, 0.5, 0.6], [0.01, float("nan"), 0.04, 0.03], [0.02, 0.02, 0.5]):
    show(f"multipletests({p}, method='holm')[1]", *multipletests(p, method="holm")[1])

# --- bootstrap: the same algorithm spelled out, to pin the Rust stream independently ------
# rand_xoshiro 0.8 Xoshiro256PlusPlus::seed_from_u64(seed): the state is four successive
# SplitMix64 outputs from x = seed; indices by Lemire's multiply-and-reject; interval ends
# by numpy's default linear quantile of the sorted bootstrap statistics.
M64 = (1 << 64) - 1


def rotl(x, k):
    return ((x << k) | (x >> (64 - k))) & M64


class Xoshiro256PlusPlus:
    def __init__(self, seed):
        x, s = seed, []
        for _ in range(4):
            x = (x + 0x9E3779B97F4A7C15) & M64
            z = x
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
            s.append(z ^ (z >> 31))
        self.s = s

    def next_u64(self):
        s = self.s
        result = (rotl((s[0] + s[3]) & M64, 23) + s[0]) & M64
        t = (s[1] << 17) & M64
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        return result


def uniform_index(rng, n):
    m = rng.next_u64() * n
    if (m & M64) < n:
        threshold = ((1 << 64) - n) % n
        while (m & M64) < threshold:
            m = rng.next_u64() * n
    return m >> 64


def bootstrap_ci(x, statistic, resamples, level, seed):
    rng = Xoshiro256PlusPlus(seed)
    values = sorted(statistic([x[uniform_index(rng, len(x))] for _ in x]) for _ in range(resamples))
    alpha = 1 - level
    return np.quantile(values, [alpha / 2, 1 - alpha / 2])


rng = Xoshiro256PlusPlus(42)
print("Xoshiro256PlusPlus::seed_from_u64(42) first 3 next_u64:", [hex(rng.next_u64()) for _ in range(3)])
BOOT = [0.62, 0.71, 0.55, 0.93, 0.48, 0.80, 0.67, 0.74, 0.59, 0.88, 0.51, 0.77, 0.69, 0.95, 0.40]
show("bootstrap_ci(BOOT, np.median, 2000, 0.95, seed=7)", *bootstrap_ci(BOOT, np.median, 2000, 0.95, 7))
show("bootstrap_ci(BOOT, np.mean, 999, 0.90, seed=7)", *bootstrap_ci(BOOT, np.mean, 999, 0.90, 7))

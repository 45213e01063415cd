"""Independent references for the skill assessment's statistics and
kinematic measures, for the oracle tests.

usage: assess_oracle.py CASES.json RESULTS.json

CASES.json is a list of cases, each {"kind": ..., ...}:
  auc       scores, positive        -> sklearn.metrics.roc_auc_score
  spearman  x, y                    -> scipy.stats.spearmanr
  peaks     x, prominence, height   -> scipy.signal.find_peaks
  sparc     speed, fs, fc, amp, pad -> the spectral arc length as
                                       Balasubramanian et al. (2015) define it
  logistic  x, y, C                 -> sklearn LogisticRegression (L2, lbfgs)
  ordinal   x, y, levels, lambda, nonnegative
                                    -> scipy.optimize.minimize of the penalised
                                       proportional-odds negative log-likelihood
  assessment  a whole assessment's inputs (demonstrator and session feature
              values, each feature's meaning, labels, ratings, options)
                                    -> its combined score, every feature's and the
                                       score's AUC and Spearman's rho, and the
                                       supervised model held out one
                                       demonstrator at a time (sklearn's
                                       LeaveOneOut; LogisticRegression for two
                                       levels without sign constraints, the
                                       bounded scipy fit otherwise), recomputed
                                       from their definitions
RESULTS.json gets one result per case, in order.
"""
import json
import sys

import numpy as np
from scipy.optimize import minimize
from scipy.signal import find_peaks
from scipy.special import expit
from scipy.stats import f_oneway, spearmanr
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import roc_auc_score
from sklearn.model_selection import LeaveOneOut


def sparc(speed, fs, fc, amp, pad):
    speed = np.asarray(speed, dtype=float)
    nfft = int(2 ** (np.ceil(np.log2(len(speed))) + pad))
    freq = np.arange(nfft) * fs / nfft
    mag = np.abs(np.fft.fft(speed, nfft))
    mag = mag / mag.max()
    keep = freq <= fc
    freq, mag = freq[keep], mag[keep]
    above = np.nonzero(mag >= amp)[0]
    freq, mag = freq[above[0]:above[-1] + 1], mag[above[0]:above[-1] + 1]
    if len(freq) < 2:
        return 0.0
    return float(-np.sum(np.sqrt((np.diff(freq) / (freq[-1] - freq[0])) ** 2 + np.diff(mag) ** 2)))


def ordinal(x, y, levels, lam, nonnegative):
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=int)
    t, f = levels - 1, x.shape[1]

    def nll(p):
        theta, w = p[:t], p[t:]
        eta = x @ w
        upper = np.where(y < t, expit(theta[np.minimum(y, t - 1)] - eta), 1.0)
        lower = np.where(y > 0, expit(theta[np.maximum(y - 1, 0)] - eta), 0.0)
        prob = np.maximum(upper - lower, 1e-300)
        if np.any(np.diff(theta) <= 0):
            return 1e300
        return -np.sum(np.log(prob)) + 0.5 * lam * w @ w

    counts = np.bincount(y, minlength=levels)
    start = np.concatenate([np.log(np.cumsum(counts)[:-1] / (len(y) - np.cumsum(counts)[:-1])), np.zeros(f)])
    bounds = [(None, None)] * t + [(0, None) if nonnegative else (None, None)] * f
    best = minimize(nll, start, method="L-BFGS-B", bounds=bounds, options={"ftol": 1e-15, "gtol": 1e-10,
                                                                          "maxiter": 10000})
    # A second, derivative-free polish from the optimum.
    polish = minimize(nll, best.x, method="Powell", bounds=bounds, options={"xtol": 1e-10, "ftol": 1e-14})
    if polish.fun < best.fun:
        best = polish
    return {"objective": float(best.fun), "thresholds": best.x[:t].tolist(), "weights": best.x[t:].tolist()}


def nan_array(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def finite_auc(scores, positive):
    scores, positive = np.asarray(scores, dtype=float), np.asarray(positive, dtype=bool)
    keep = np.isfinite(scores)
    if keep.sum() == 0 or positive[keep].all() or not positive[keep].any():
        return None
    return float(roc_auc_score(positive[keep].astype(int), scores[keep]))


def finite_spearman(x, y):
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y)
    if keep.sum() < 3 or np.ptp(x[keep]) == 0 or np.ptp(y[keep]) == 0:
        return None
    return float(spearmanr(x[keep], y[keep]).correlation)


def robust_scale(values):
    """Median and 1.4826 MAD; the mean absolute deviation times sqrt(pi/2)
    where the MAD is 0."""
    v = values[np.isfinite(values)]
    if len(v) == 0:
        return np.nan, 0.0
    centre = np.median(v)
    mad = np.median(np.abs(v - centre))
    if mad > 0:
        return centre, 1.4826 * mad
    return centre, np.mean(np.abs(v - centre)) * np.sqrt(np.pi / 2)


def standardise(values, centre, scale, clip):
    if not scale > 0:
        return np.where(np.isnan(values), np.nan, 0.0)
    return np.clip((values - centre) / scale, -clip, clip)


def reliability(values, group):
    """ICC(1,k) of group means = 1 - MS_within / MS_between = 1 - 1 / F of
    the one-way ANOVA."""
    keep = np.isfinite(values)
    samples = [values[keep & (group == g)] for g in np.unique(group[keep])]
    if len(samples) < 2 or sum(len(s) for s in samples) - len(samples) < 1:
        return None
    f = f_oneway(*samples).statistic
    if not np.isfinite(f):
        return 1.0
    return float(np.clip(1 - 1 / f, 0, 1)) if f > 0 else 0.0


def fit_levels(x, y, levels, lam, nonnegative):
    """Thresholds and weights of the penalised proportional-odds model:
    scikit-learn's logistic regression where it is that model (two levels,
    free signs), the bounded scipy fit otherwise."""
    if levels == 2 and not nonnegative:
        model = LogisticRegression(C=1.0 / lam, tol=1e-12, max_iter=100000).fit(x, y)
        return np.array([-model.intercept_[0]]), model.coef_[0]
    theta, w, _ = ordinal_fast(x, y, levels, lam, nonnegative)
    return theta, w


def level_probabilities(theta, eta):
    cumulative = np.concatenate([expit(theta - eta), [1.0]])
    return np.diff(np.concatenate([[0.0], cumulative]))


def assessment(c):
    x = np.array([nan_array(row) for row in c["demonstrator_features"]])
    xs = np.array([nan_array(row) for row in c["session_features"]])
    session_of = np.asarray(c["session_demonstrator"], dtype=int)
    features = c["features"]
    clip = c["clip"]
    m, f = x.shape

    def transformed(values, j):
        return np.log(np.maximum(values, 1e-12)) if features[j]["log_scale"] else values

    # The combined score.
    out = {"reliability": [], "weight": [], "score": None}
    numerator, denominator = np.zeros(m), np.zeros(m)
    for j, feature in enumerate(features):
        r = None
        if feature["per_session"] and feature["replicated"]:
            r = reliability(transformed(xs[:, j], j), session_of)
        out["reliability"].append(r)
        w = 0.0
        if feature["in_score"]:
            rr = min(c["prior_reliability"] if r is None else r, c["max_reliability"])
            w = np.sqrt(rr) / (1 - rr)
        out["weight"].append(w)
        z = standardise(transformed(x[:, j], j), *robust_scale(transformed(x[:, j], j)), clip)
        measured = np.isfinite(z) & (w > 0)
        numerator[measured] += w * feature["better"] * z[measured]
        denominator[measured] += w
    score = np.where(denominator > 0, numerator / np.where(denominator > 0, denominator, 1), np.nan)
    out["score"] = score.tolist()

    # Agreement with the levels and ratings, every feature alone and combined.
    level = np.asarray(c["level"], dtype=int)
    k = c["levels"]
    extreme = (level == 0) | (level == k - 1)
    highest = level == k - 1
    rating = nan_array(c["rating"])
    level_value = np.where(level >= 0, level, np.nan).astype(float)

    def agreement(values):
        return {"auc": finite_auc(values[extreme], highest[extreme]),
                "spearman_level": finite_spearman(values, level_value) if k >= 2 else None,
                "spearman_rating": finite_spearman(values, rating)}

    out["features"] = [agreement(feature["better"] * x[:, j]) for j, feature in enumerate(features)]
    out["combined"] = agreement(score)

    # The supervised model, one demonstrator held out at a time.
    columns = [j for j, feature in enumerate(features) if feature["in_score"]]
    labelled = np.nonzero(level >= 0)[0]
    nonnegative = c["nonnegative"]

    def design(rows, fit_rows):
        z = np.zeros((len(rows), len(columns)))
        for i, j in enumerate(columns):
            train = transformed(x[fit_rows, j], j)
            values = standardise(transformed(x[rows, j], j), *robust_scale(train), clip)
            z[:, i] = np.where(np.isfinite(values), features[j]["better"] * values, 0.0)
        return z

    def fit(rows, lam):
        present = sorted(set(level[rows]))
        compact = np.array([present.index(v) for v in level[rows]])
        theta, w = fit_levels(design(rows, rows), compact, len(present), lam, nonnegative)
        return present, theta, w

    def choose_lambda(rows):
        present = sorted(set(level[rows]))
        best, best_loss = 1.0, np.inf
        for lam in c["lambdas"]:
            loss, cases = 0.0, 0
            for train, held in LeaveOneOut().split(rows):
                if sorted(set(level[rows[train]])) != present:
                    continue
                fitted_levels, theta, w = fit(rows[train], lam)
                eta = design(rows[held], rows[train]) @ w
                for e, r in zip(eta, rows[held]):
                    loss -= np.log(max(level_probabilities(theta, e)[present.index(level[r])], 1e-6))
                    cases += 1
            if cases == 0:
                return 1.0
            loss /= cases
            if loss <= best_loss + 1e-12:
                best, best_loss = lam, loss
        return best

    held_score = [None] * m
    held_level = [None] * m
    chosen = []
    for train, held in LeaveOneOut().split(labelled):
        rows, h = labelled[train], labelled[held][0]
        if len(set(level[rows])) < 2:
            continue
        lam = choose_lambda(rows)
        present, theta, w = fit(rows, lam)
        eta = float((design(np.array([h]), rows) @ w)[0])
        held_score[h] = eta
        held_level[h] = int(present[int(np.argmax(level_probabilities(theta, eta)))])
        chosen.append(lam)
    held = nan_array(held_score)
    out["held_out_score"] = held_score
    out["held_out_level"] = held_level
    out["lambdas"] = chosen
    folds = [d for d in range(m) if held_level[d] is not None]
    out["accuracy"] = float(np.mean([held_level[d] == level[d] for d in folds])) if folds else None
    out["supervised"] = agreement(held)
    return out


def ordinal_fast(x, y, levels, lam, nonnegative):
    """The same penalised proportional-odds fit with its analytic gradient,
    the thresholds as theta_0 and log increments so that they stay ordered:
    for the many fits of a cross-validation."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=int)
    t, f = levels - 1, x.shape[1]
    has_upper, has_lower = y < t, y > 0

    def thresholds(a):
        return np.cumsum(np.concatenate([a[:1], np.exp(a[1:t])]))

    def objective(p):
        a, w = p[:t], p[t:]
        theta = thresholds(a)
        eta = x @ w
        u = np.where(has_upper, theta[np.minimum(y, t - 1)] - eta, 0.0)
        l = np.where(has_lower, theta[np.maximum(y - 1, 0)] - eta, 0.0)
        fu, fl = np.where(has_upper, expit(u), 1.0), np.where(has_lower, expit(l), 0.0)
        du, dl = np.where(has_upper, fu * (1 - fu), 0.0), np.where(has_lower, fl * (1 - fl), 0.0)
        prob = np.maximum(fu - fl, 1e-300)
        value = -np.sum(np.log(prob)) + 0.5 * lam * w @ w
        # d(-log P) / d theta_k and / d eta, per case.
        d_theta = np.zeros(t)
        np.add.at(d_theta, np.minimum(y, t - 1)[has_upper], -(du / prob)[has_upper])
        np.add.at(d_theta, np.maximum(y - 1, 0)[has_lower], (dl / prob)[has_lower])
        d_eta = (du - dl) / prob
        # theta_k = a_0 + sum_{i=1..k} exp(a_i).
        d_a = np.zeros(t)
        d_a[0] = d_theta.sum()
        for i in range(1, t):
            d_a[i] = np.exp(a[i]) * d_theta[i:].sum()
        return value, np.concatenate([d_a, x.T @ d_eta + lam * w])

    counts = np.bincount(y, minlength=levels)
    cumulative = np.cumsum(counts)[:-1]
    theta0 = np.log(cumulative / (len(y) - cumulative))
    start = np.concatenate([theta0[:1], np.log(np.maximum(np.diff(theta0), 1e-3)), np.zeros(f)])
    bounds = [(None, None)] * t + [(0, None) if nonnegative else (None, None)] * f
    best = minimize(objective, start, jac=True, method="L-BFGS-B", bounds=bounds,
                    options={"ftol": 1e-15, "gtol": 1e-11, "maxiter": 10000, "maxcor": 30})
    return thresholds(best.x[:t]), best.x[t:], float(best.fun)


def main():
    cases = json.load(open(sys.argv[1]))
    results = []
    for c in cases:
        kind = c["kind"]
        if kind == "auc":
            results.append(float(roc_auc_score(np.asarray(c["positive"], dtype=int), c["scores"])))
        elif kind == "spearman":
            results.append(float(spearmanr(c["x"], c["y"]).correlation))
        elif kind == "peaks":
            peaks, _ = find_peaks(np.asarray(c["x"]), prominence=c["prominence"], height=c["height"])
            results.append(peaks.tolist())
        elif kind == "sparc":
            results.append(sparc(c["speed"], c["fs"], c["fc"], c["amp"], c["pad"]))
        elif kind == "logistic":
            model = LogisticRegression(C=c["C"], tol=1e-12, max_iter=100000)
            model.fit(np.asarray(c["x"]), np.asarray(c["y"]))
            results.append({"weights": model.coef_[0].tolist(), "intercept": float(model.intercept_[0])})
        elif kind == "ordinal":
            results.append(ordinal(c["x"], c["y"], c["levels"], c["lambda"], c["nonnegative"]))
        elif kind == "assessment":
            results.append(assessment(c))
        else:
            raise SystemExit("unknown case kind " + kind)
    json.dump(results, open(sys.argv[2], "w"))


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Makes tests/stats/goldens.json: fixed data and the values scipy / scikit-learn give on it.

Run once (the output is committed):
    /opt/shgrain-venvs/oracle/bin/python tests/stats/make_goldens.py
The data are stored in the JSON, so the Rust tests read exactly the same numbers.
"""
import json
import os

import numpy as np
import scipy
import sklearn
from scipy import stats
from sklearn.cluster import KMeans
from sklearn.feature_selection import mutual_info_regression
from sklearn.metrics import adjusted_rand_score, silhouette_score
from sklearn.mixture import GaussianMixture

rng = np.random.default_rng(20240611)
out = {"versions": {"numpy": np.__version__, "scipy": scipy.__version__, "scikit-learn": sklearn.__version__}}

# normality: sizes across Royston's branches (n <= 11, n > 11) and shapes (normal, skewed, heavy)
norm = []
for n, kind in [(8, "normal"), (11, "exponential"), (20, "normal"), (50, "exponential"),
                (200, "t3"), (500, "normal"), (1000, "uniform")]:
    x = {"normal": rng.normal(2.0, 3.0, n), "exponential": rng.exponential(1.0, n),
         "t3": rng.standard_t(3, n), "uniform": rng.uniform(0, 1, n)}[kind]
    k2, pk = stats.normaltest(x)
    w, pw = stats.shapiro(x)
    norm.append(dict(n=n, kind=kind, x=x.tolist(), k2=float(k2), k2_p=float(pk), w=float(w), w_p=float(pw)))
out["normality"] = norm

# Spearman, with ties in one case
sp = []
for n, ties in [(30, False), (200, True), (500, False)]:
    x = rng.normal(size=n)
    y = 0.3 * x + rng.normal(size=n)
    if ties:
        x = np.round(x, 1)
    r, p = stats.spearmanr(x, y)
    sp.append(dict(x=x.tolist(), y=y.tolist(), rho=float(r), p=float(p)))
out["spearman"] = sp

# mutual information (KSG, k neighbours) with scikit-learn
mi = []
for n, k, case in [(300, 3, "linear"), (500, 3, "quadratic"), (400, 5, "independent")]:
    x = rng.uniform(-1, 1, n)
    y = {"linear": 2 * x + 0.5 * rng.normal(size=n), "quadratic": x ** 2 + 0.1 * rng.normal(size=n),
         "independent": rng.normal(size=n)}[case]
    v = mutual_info_regression(x.reshape(-1, 1), y, n_neighbors=k, random_state=0)[0]
    mi.append(dict(case=case, k=k, x=x.tolist(), y=y.tolist(), mi=float(v)))
out["mutual_information"] = mi

# K-Means on three blobs in 2-D
c = np.array([[0, 0], [6, 1], [2, 7]])
X = np.vstack([ci + rng.normal(scale=[1.0, 0.7], size=(100, 2)) for ci in c])
km = KMeans(3, n_init=10, random_state=0).fit(X)
out["kmeans"] = dict(x=X.tolist(), k=3, inertia=float(km.inertia_), labels=km.labels_.tolist(),
                     silhouette=float(silhouette_score(X, km.labels_)))

# Gaussian mixture, full covariances, converged tightly
A = np.array([[1.0, 0.8], [0.8, 1.0]])
Y = np.vstack([rng.multivariate_normal([0, 0], A, 300), rng.multivariate_normal([5, 0], [[0.3, 0], [0, 2.0]], 200),
               rng.multivariate_normal([2, 5], [[1.0, -0.5], [-0.5, 0.6]], 100)])
gm = GaussianMixture(3, covariance_type="full", n_init=10, tol=1e-12, max_iter=5000, random_state=0).fit(Y)
order = np.argsort(gm.means_[:, 0] + 10 * gm.means_[:, 1])
out["gmm"] = dict(x=Y.tolist(), k=3, weights=gm.weights_[order].tolist(), means=gm.means_[order].tolist(),
                  covariances=gm.covariances_[order].tolist(), mean_log_likelihood=float(gm.score(Y)),
                  bic=float(gm.bic(Y)), labels=gm.predict(Y).tolist())
gm1 = GaussianMixture(1, covariance_type="full", random_state=0).fit(Y)
out["gmm"]["bic_k1"] = float(gm1.bic(Y))

# adjusted Rand index on random labellings
ari = []
for n, ka, kb in [(50, 3, 4), (200, 5, 5), (30, 2, 6)]:
    a = rng.integers(0, ka, n)
    b = np.where(rng.uniform(size=n) < 0.6, a, rng.integers(0, kb, n))
    ari.append(dict(a=a.tolist(), b=b.tolist(), ari=float(adjusted_rand_score(a, b))))
out["ari"] = ari

path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "goldens.json")
with open(path, "w") as f:
    json.dump(out, f)
print("wrote", path)

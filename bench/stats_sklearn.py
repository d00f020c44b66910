#!/usr/bin/env python3
"""usage: stats_sklearn.py COEFFS.csv [--var 0.99] [--seed 0]

The scikit-learn version of what `shgrain analyze` does for clustering, timed per stage in
wall-clock and CPU seconds: relative perturbations c_i/c0, PCA(var, svd_solver="full"),
for Nc = 1..8 KMeans(n_init=10) + average inertia + Euclidean silhouette and
GaussianMixture(full, n_init=10) + BIC + silhouette of its labels.
Run with OPENBLAS_NUM_THREADS=1 (two-core machine).
"""
import argparse
import os
import time

for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ.setdefault(v, "1")
import numpy as np  # noqa: E402
from sklearn.cluster import KMeans  # noqa: E402
from sklearn.decomposition import PCA  # noqa: E402
from sklearn.metrics import silhouette_score  # noqa: E402
from sklearn.mixture import GaussianMixture  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("csv")
ap.add_argument("--var", type=float, default=0.99)
ap.add_argument("--seed", type=int, default=0)
a = ap.parse_args()
T = {}


def stage(name, t0, c0):
    T[name] = (time.perf_counter() - t0, time.process_time() - c0)


t0, c0 = time.perf_counter(), time.process_time()
X = np.loadtxt(a.csv, delimiter=",", skiprows=1, ndmin=2, converters={0: lambda s: 0.0})[:, 1:]
stage("load", t0, c0)
t0, c0 = time.perf_counter(), time.process_time()
R = X[:, 1:] / X[:, :1]
pca = PCA(n_components=a.var, svd_solver="full").fit(R)
Z = pca.transform(R)
stage("pca", t0, c0)
t0, c0 = time.perf_counter(), time.process_time()
for k in range(1, 9):
    km = KMeans(k, n_init=10, random_state=a.seed).fit(Z)
    if k > 1:
        silhouette_score(Z, km.labels_)
    g = GaussianMixture(k, covariance_type="full", n_init=10, random_state=a.seed).fit(Z)
    g.bic(Z)
    if k > 1:
        silhouette_score(Z, g.predict(Z))
stage("clustering", t0, c0)
print(f"{R.shape[0]} grains, m = {pca.n_components_}")
for k, (w, c) in T.items():
    print(f"{k:12s} wall {w:8.3f} s   cpu {c:8.3f} s")
print(f"{'pca+cluster':12s} wall {T['pca'][0] + T['clustering'][0]:8.3f} s   cpu {T['pca'][1] + T['clustering'][1]:8.3f} s")

"""Reference values for the two-sample statistics of shgrain (src/generate/compare.rs), from
scipy and scikit-learn on fixed, formula-defined data sets (the same formulas are in
tests/gen/validate.rs). Run with the oracle venv:
    /opt/shgrain-venvs/oracle/bin/python tests/gen/validate_oracle.py
and paste the printed numbers into tests/gen/validate.rs."""
import numpy as np
from scipy.stats import ks_2samp, wasserstein_distance
from scipy.spatial.distance import cdist
from sklearn.neighbors import KNeighborsClassifier, NearestNeighbors
from sklearn.preprocessing import StandardScaler
from sklearn.model_selection import PredefinedSplit, cross_val_predict

a = np.array([2.0 * np.sin(1.3 * i + 0.2) + 0.01 * i for i in range(60)])
b = np.array([1.5 * np.cos(0.7 * j) + 0.4 for j in range(45)])
print("ks", repr(ks_2samp(a, b).statistic))
print("w1", repr(wasserstein_distance(a, b)))

c0 = np.array([[np.sin(1.1 * i), 2.0 * np.cos(0.7 * i), np.sin(0.37 * i + 1.0)] for i in range(40)])
c1 = np.array([[np.sin(0.9 * j) + 0.5, 2.0 * np.cos(1.3 * j) + 0.3, np.sin(0.53 * j)] for j in range(40)])
x = np.vstack([c0, c1])
y = np.array([0] * 40 + [1] * 40)
folds = np.arange(80) % 5
z = StandardScaler().fit_transform(x)
pred = cross_val_predict(KNeighborsClassifier(n_neighbors=5), z, y, cv=PredefinedSplit(folds))
print("knn", repr(float(np.mean(pred == y))))


def inside(s, p, k):
    nn = NearestNeighbors(n_neighbors=k + 1).fit(s)
    d, _ = nn.kneighbors(s)
    radii = d[:, k]
    return float(np.mean((cdist(p, s) <= radii[None, :]).any(axis=1)))


real = c0
fake = 0.8 * c1[:30] + 0.6
print("precision", repr(inside(real, fake, 3)))
print("recall", repr(inside(fake, real, 3)))

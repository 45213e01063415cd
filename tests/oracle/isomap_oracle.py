"""scikit-learn's Isomap on the points of a CSV file, for the oracle tests.

usage: isomap_oracle.py POINTS.csv K N_COMPONENTS OUT_PREFIX

Writes OUT_PREFIX.dist (dist_matrix_, float64, row-major), OUT_PREFIX.emb
(embedding_, float64, row-major) and OUT_PREFIX.rv (one residual variance
per line, d = 1..N_COMPONENTS, computed with numpy from those two outputs
over the pairs i < j), and prints the wall time and peak memory of the fit.
With OUT_PREFIX "-" nothing is written (for the benchmark: the fit alone).
"""
import resource
import sys
import time

import numpy as np
from scipy.spatial.distance import pdist
from sklearn.manifold import Isomap


def main():
    points_file, k, dims, prefix = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    x = np.loadtxt(points_file, delimiter=",", ndmin=2)
    start = time.perf_counter()
    iso = Isomap(n_neighbors=k, n_components=dims)
    emb = iso.fit_transform(x)
    seconds = time.perf_counter() - start
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print("seconds %.6f peak_kib %d" % (seconds, peak_kib), flush=True)
    if prefix == "-":
        return
    dist = iso.dist_matrix_
    np.ascontiguousarray(dist, dtype=np.float64).tofile(prefix + ".dist")
    np.ascontiguousarray(emb, dtype=np.float64).tofile(prefix + ".emb")
    upper = dist[np.triu_indices(len(x), 1)]
    with open(prefix + ".rv", "w") as out:
        for d in range(1, dims + 1):
            rho = np.corrcoef(upper, pdist(emb[:, :d]))[0, 1]
            out.write("%.17g\n" % (1.0 - rho * rho))


if __name__ == "__main__":
    main()

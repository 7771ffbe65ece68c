#!/usr/bin/env python3
"""filterpy peer of `cargo bench -p taraz-filter --bench forms` (docs/performance.md,
"Filter forms"): one 15-state predict + update with 3 measurements, the same matrices
(the bench's LCG, column-major fill), in filterpy's Joseph-form KalmanFilter, its
SquareRootKalmanFilter and UnscentedKalmanFilter (Merwe points
alpha=1, beta=2, kappa=0, the taraz default) on the linear model. (filterpy 2.0.0's InformationFilter fails in its log-likelihood
on these shapes; left out.)

Run single-threaded, in the same session as the Rust bench:

    pip install filterpy==2.0.0 numpy==2.2.6
    OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 python3 benches/python/filterpy_forms.py
"""

import timeit

import numpy as np
from filterpy.kalman import (KalmanFilter, MerweScaledSigmaPoints,
                             SquareRootKalmanFilter, UnscentedKalmanFilter)

N, M = 15, 3
MASK = (1 << 64) - 1


def det_matrix(rows, cols, seed):
    """The bench's `det_matrix`: LCG values in [-0.5, 0.5), filled column by column."""
    s = seed
    out = np.zeros((rows, cols))
    for j in range(cols):
        for i in range(rows):
            s = (s * 6364136223846793005 + 1442695040888963407) & MASK
            out[i, j] = (s >> 11) / float(1 << 53) - 0.5
    return out


def spd(k, seed):
    a = det_matrix(k, k, seed)
    return a @ a.T + np.eye(k)


x0 = det_matrix(N, 1, 1)
p0 = spd(N, 2)
phi = np.eye(N) + det_matrix(N, N, 3) * 0.01
qd = spd(N, 4) * 1e-4
h = det_matrix(M, N, 5)
r = spd(M, 6) * 0.1
z = det_matrix(M, 1, 7)


def kf_step():
    kf = KalmanFilter(dim_x=N, dim_z=M)
    kf.x, kf.P, kf.F, kf.Q, kf.H, kf.R = x0.copy(), p0.copy(), phi, qd, h, r
    return kf


def timed(name, setup, step, reps=2000):
    obj = setup()
    state = obj.__dict__.copy()

    def run():
        obj.__dict__.update(state)  # the same prior every iteration
        step(obj)

    run()
    best = min(timeit.repeat(run, number=reps, repeat=5)) / reps
    print(f"{name:38s} {best * 1e6:8.1f} us")
    return best


def sr_setup():
    f = SquareRootKalmanFilter(dim_x=N, dim_z=M)
    f.x, f.P, f.F, f.Q, f.H, f.R = x0.copy(), p0.copy(), phi, qd, h, r
    return f


def ukf_setup():
    pts = MerweScaledSigmaPoints(N, alpha=1.0, beta=2.0, kappa=0.0)
    f = UnscentedKalmanFilter(dim_x=N, dim_z=M, dt=1.0, fx=lambda x, dt: phi @ x,
                              hx=lambda x: h @ x, points=pts)
    f.x, f.P, f.Q, f.R = x0.ravel().copy(), p0.copy(), qd, r
    return f


def step(f):
    f.predict()
    f.update(z)


def ukf_step(f):
    f.predict()
    f.update(z.ravel())


print(f"numpy {np.__version__}, one 15-state predict + update (3 measurements)")
base = timed("KalmanFilter (Joseph)", kf_step, step)
for name, setup, st in [("SquareRootKalmanFilter", sr_setup, step),
                        ("UnscentedKalmanFilter", ukf_setup, ukf_step)]:
    t = timed(name, setup, st, reps=500)
    print(f"{'':38s} {t / base:8.2f} x KalmanFilter")

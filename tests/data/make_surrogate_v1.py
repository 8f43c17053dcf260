"""Write the format-version-1 surrogate files of tests/data (run once, with the code of commit 79575bd).

``surrogate_v1_lm-mlp.npz`` (the network layout), ``surrogate_v1_lm-mlp-fast.npz`` and ``surrogate_v1_rbf.npz``
(the regressor layout), and ``surrogate_v1_expected.npz``: probe inputs ``X`` and each file's ``predict`` /
``predict_eta`` of them, which today's reader must reproduce bit for bit (tests/surrogate/test_fileformat_v1.py).

    PYTHONPATH=$PWD python tests/data/make_surrogate_v1.py
"""

import os

import numpy as np

from cranelib.surrogate import Surrogate

HERE = os.path.dirname(os.path.abspath(__file__))


def data():
    rng = np.random.default_rng(18)
    X = rng.uniform(0.5, 1.5, size=(60, 5))
    t = np.linspace(0.0, 1.0, 30)
    curves = np.outer(X[:, 0] ** 2, np.sin(3 * t)) + np.outer(X[:, 1] * X[:, 2], np.cos(2 * t)) + 0.1 * X[:, 3:4]
    return X, curves, t


def main():
    X, curves, t = data()
    fits = {
        "lm-mlp": dict(regressor="lm-mlp", hidden=(4,), epochs=5, restarts=2, n_jobs=1),
        "lm-mlp-fast": dict(regressor="lm-mlp-fast", regressor_options=dict(hidden=(4,), epochs=5, n_jobs=1)),
        "rbf": dict(regressor="rbf", split=(0.8, 0.1, 0.1)),
    }
    probe = np.random.default_rng(19).uniform(0.6, 1.4, size=(7, 5))
    expected = {"X": probe}
    for name, kw in fits.items():
        sur = Surrogate.fit(X, curves, t, p=2, seed=5, **kw)
        sur.save(os.path.join(HERE, f"surrogate_v1_{name}.npz"), overwrite=True)
        expected[f"{name}_predict"] = sur.predict(probe, warn=False)
        expected[f"{name}_predict_eta"] = sur.predict_eta(probe, warn=False)
    np.savez(os.path.join(HERE, "surrogate_v1_expected.npz"), **expected)


if __name__ == "__main__":
    main()

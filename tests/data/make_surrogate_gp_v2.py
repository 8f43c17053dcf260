"""Write ``surrogate_v2_gp.npz``, a ``gp`` surrogate saved by the code before the shared-kernel GP (issue 21:
one scikit-learn optimization per coordinate from sklearn's default start), and ``surrogate_v2_gp_expected.npz``:
probe inputs ``X`` and the file's ``predict`` / ``predict_eta`` of them, which today's reader must reproduce bit for
bit (tests/surrogate/test_fileformat_gp.py). Run once, with the code of commit f3109d8:

    PYTHONPATH=$PWD python tests/data/make_surrogate_gp_v2.py
"""

import os

import numpy as np

from cranelib.surrogate import Surrogate

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    rng = np.random.default_rng(18)
    X = rng.uniform(0.5, 1.5, size=(60, 5))
    t = np.linspace(0.0, 1.0, 30)
    curves = np.outer(X[:, 0] ** 2, np.sin(3 * t)) + np.outer(X[:, 1] * X[:, 2], np.cos(2 * t)) + 0.1 * X[:, 3:4]
    sur = Surrogate.fit(X, curves, t, p=2, seed=5, regressor="gp",
                        regressor_options=dict(n_restarts_optimizer=0, max_iter=50, hyper_rows=40))
    sur.save(os.path.join(HERE, "surrogate_v2_gp.npz"), overwrite=True)
    probe = np.random.default_rng(19).uniform(0.6, 1.4, size=(7, 5))
    np.savez(os.path.join(HERE, "surrogate_v2_gp_expected.npz"), X=probe, predict=sur.predict(probe, warn=False),
             predict_eta=sur.predict_eta(probe, warn=False))


if __name__ == "__main__":
    main()

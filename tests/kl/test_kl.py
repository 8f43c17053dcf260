"""Tests for cranelib.kl.expansion: KL expansion of a discretized process (Trinh 2023, Eqs. 9–15)."""

import numpy as np
import pytest

from cranelib.kl.expansion import KLExpansion, NotFittedError, covariance_norm_curve, quadrature_weights

# --------------------------------------------------------------------------- Brownian motion
# W(t) on [0, 1] has C(s, t) = min(s, t) and the KL pairs
#   lambda_k = 1 / ((k - 1/2)^2 pi^2),  phi_k(t) = sqrt(2) sin((k - 1/2) pi t).
M = 200  # intervals; nt = 201, h = 0.005
NS = 10_000
K = 4  # leading modes checked
T = np.linspace(0.0, 1.0, M + 1)
H = 1.0 / M
KK = np.arange(1, K + 1)
LAM_EXACT = 1.0 / ((KK - 0.5) ** 2 * np.pi**2)
PHI_EXACT = np.sqrt(2.0) * np.sin(np.outer(T, KK - 0.5) * np.pi)


def brownian_paths(ns, seed=0):
    rng = np.random.default_rng(seed)
    steps = rng.standard_normal((ns, M)) * np.sqrt(H)
    return np.concatenate([np.zeros((ns, 1)), np.cumsum(steps, axis=1)], axis=1)


@pytest.fixture(scope="module")
def bm_paths():
    return brownian_paths(NS)


@pytest.fixture(scope="module")
def bm_kl(bm_paths):
    return KLExpansion.fit(bm_paths, T)


def nystrom_spectrum(weights):
    """Eigenpairs of the *exact* discretized covariance min(t_i, t_j) (no sampling error)."""
    w = quadrature_weights(T, weights)
    s = np.sqrt(w)
    lam, psi = np.linalg.eigh(s[:, None] * np.minimum.outer(T, T) * s[None, :])
    return lam[::-1], (psi / s[:, None])[:, ::-1], w


def test_discretization_bias_trapezoid_vs_unweighted():
    # The trapezoid (Nystrom) eigenvalues have an O(h^2) bias, ~ ((k - 1/2) pi h)^2 / 12; the
    # plain matrix problem C phi = lambda phi, rescaled by h, is O(h) off (the end point t = 1
    # gets weight h instead of h/2). This is why the weights matter on a grid with end points.
    lam_w = nystrom_spectrum("trapezoid")[0][:K]
    lam_n = nystrom_spectrum(None)[0][:K] * H
    bias_w = np.abs(lam_w / LAM_EXACT - 1)
    bias_n = np.abs(lam_n / LAM_EXACT - 1)
    assert np.all(bias_w < 2 * ((KK - 0.5) * np.pi * H) ** 2 / 12)
    assert np.all(bias_n > 0.5 * H)
    assert np.all(bias_w < bias_n / 10)


def test_brownian_eigenvalues(bm_kl):
    # For Gaussian data the sample eigenvalue of a simple population eigenvalue has relative
    # std sqrt(2 / (Ns - 1)) (Anderson 1963) and an O(1/Ns) bias (negligible here). We allow 5
    # sigma, plus the deterministic discretization bias bounded in the test above.
    sigma = np.sqrt(2.0 / (NS - 1))  # 1.4 %
    disc = 2 * ((KK - 0.5) * np.pi * H) ** 2 / 12
    rel = np.abs(bm_kl.eigenvalues[:K] / LAM_EXACT - 1)
    assert np.all(rel < 5 * sigma + disc), rel


def test_brownian_eigenfunctions(bm_kl):
    # First-order perturbation theory: phi_hat_k - phi_k ~ sum_{j != k} c_kj z_j phi_j / sqrt(Ns)
    # with c_kj = sqrt(lambda_k lambda_j) / (lambda_k - lambda_j), z_j iid N(0, 1), so
    # E ||phi_hat_k - phi_k||^2 = (1/Ns) sum_j c_kj^2. Allow 5 "sigma": ||err|| < 5 sqrt(E),
    # plus the discretization error, measured as the distance between the exact Nystrom
    # eigenvector and the continuous eigenfunction.
    lam_d, phi_d, w = nystrom_spectrum("trapezoid")
    lam_d = lam_d[: M // 2]
    for k in range(K):
        others = np.delete(lam_d, k)
        e2 = np.sum(lam_d[k] * others / (lam_d[k] - others) ** 2) / NS
        disc = np.sqrt(w @ (phi_d[:, k] * np.sign(w @ phi_d[:, k]) - PHI_EXACT[:, k]) ** 2)
        assert disc < 1e-3
        phi = bm_kl.eigenfunctions[:, k]
        err = min(np.sqrt(w @ (phi - PHI_EXACT[:, k]) ** 2), np.sqrt(w @ (phi + PHI_EXACT[:, k]) ** 2))
        assert err < 5 * np.sqrt(e2) + disc, (k, err, np.sqrt(e2))


def test_sign_convention(bm_kl):
    # Documented convention: integral of each eigenfunction positive. For BM this is +sqrt(2) sin.
    phi = bm_kl.eigenfunctions
    assert np.all(bm_kl.weights @ phi[:, :K] > 0)
    assert np.all(np.sum(phi[:, :K] * PHI_EXACT, axis=0) > 0)


def test_orthonormal_in_weighted_inner_product(bm_kl):
    r = bm_kl.rank
    phi = bm_kl.eigenfunctions[:, :r]
    np.testing.assert_allclose(phi.T @ (bm_kl.weights[:, None] * phi), np.eye(r), atol=1e-10)


def test_unweighted_option_err_nearly_identical(bm_paths):
    klw = KLExpansion.fit(bm_paths[:2000], T)
    kln = KLExpansion.fit(bm_paths[:2000], T, weights=None)
    assert np.all(kln.weights == 1.0)
    phi = kln.eigenfunctions[:, :10]
    np.testing.assert_allclose(phi.T @ phi, np.eye(10), atol=1e-10)
    np.testing.assert_allclose(kln.eigenvalues[:K] * H, klw.eigenvalues[:K], rtol=2e-2)
    p = np.arange(1, 21)
    np.testing.assert_allclose(kln.err(p), klw.err(p), rtol=3e-2)


# --------------------------------------------------------------------------- algebraic properties
def lowrank_curves(ns=300, nt=60, seed=1, noise=1e-3):
    """Smooth random curves with a well-separated, decaying spectrum."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 2.0, nt) ** 1.3  # non-uniform grid
    basis = np.array([np.sin((j + 1) * np.pi * t / t[-1]) for j in range(6)]).T
    amp = 3.0 ** -np.arange(6)
    x = 5.0 + np.cos(t) + (rng.standard_normal((ns, 6)) * amp) @ basis.T
    return x + noise * rng.standard_normal((ns, nt)), t


def test_full_order_reconstruction_exact():
    x, t = lowrank_curves()
    kl = KLExpansion.fit(x, t)
    assert kl.rank == x.shape[1]  # noise makes the covariance full rank (Ns > nt)
    np.testing.assert_allclose(kl.project(x, kl.rank), x, rtol=0, atol=1e-11 * np.abs(x).max())
    # Rank-deficient case (Ns < nt): the data still lie in mean + span(phi_1..phi_rank).
    x2 = x[:20]
    kl2 = KLExpansion.fit(x2, t)
    assert kl2.rank == 19
    np.testing.assert_allclose(kl2.project(x2, kl2.rank), x2, rtol=0, atol=1e-10 * np.abs(x).max())


def test_eta_centred_uncorrelated_unit_variance():
    x, t = lowrank_curves()
    kl = KLExpansion.fit(x, t)
    p = 12
    eta = kl.transform(x, p)
    assert eta.shape == (x.shape[0], p)
    np.testing.assert_allclose(eta.mean(axis=0), 0.0, atol=1e-10)
    np.testing.assert_allclose(np.cov(eta, rowvar=False, ddof=1), np.eye(p), atol=1e-9)
    # 1-D input gives 1-D output; reconstruct inverts on the retained modes.
    np.testing.assert_allclose(kl.transform(x[3], p), eta[3])
    np.testing.assert_allclose(kl.reconstruct(eta)[3], kl.reconstruct(eta[3]))
    assert kl.transform(x, 0).shape == (x.shape[0], 0)
    np.testing.assert_allclose(kl.reconstruct(np.zeros((2, 0))), np.tile(kl.mean, (2, 1)))


def test_trace_and_attributes():
    x, t = lowrank_curves()
    kl = KLExpansion.fit(x, t)
    w = quadrature_weights(t)
    c = np.cov(x, rowvar=False, ddof=1)
    np.testing.assert_allclose(kl.covariance, c, rtol=1e-12, atol=1e-14 * np.abs(c).max())
    np.testing.assert_allclose(kl.mean, x.mean(axis=0), rtol=1e-14)
    np.testing.assert_allclose(kl.trace, np.sum(w * np.diag(c)), rtol=1e-13)
    np.testing.assert_allclose(kl.eigenvalues.sum(), kl.trace, rtol=1e-12)
    assert kl.n_samples == x.shape[0]
    assert np.all(np.diff(kl.eigenvalues) <= 0) and np.all(kl.eigenvalues >= 0)
    assert kl.eigenfunctions.shape == (t.size, t.size)
    with pytest.raises(ValueError):  # read-only views
        kl.mean[0] = 1.0


def test_err_monotone_and_truncation_order():
    x, t = lowrank_curves()
    kl = KLExpansion.fit(x, t)
    p = np.arange(kl.rank + 1)
    e = kl.err(p)
    assert e.shape == p.shape
    assert e[0] == 1.0 and np.all(np.diff(e) <= 0) and np.all(e >= 0)
    assert e[-1] < 1e-12
    lam = kl.eigenvalues
    np.testing.assert_allclose(e[:10], 1 - np.cumsum(np.r_[0, lam])[:10] / kl.trace, atol=1e-13)
    assert isinstance(kl.err(3), float) and kl.err(3) == e[3]
    for tol in (0.5, 1e-2, 1e-4, 1e-6):
        q = kl.truncation_order(tol)
        assert e[q] < tol and (q == 0 or e[q - 1] >= tol)


def test_chunked_fit_equals_one_shot():
    x, t = lowrank_curves(ns=257)
    ref = KLExpansion.fit(x, t)
    scale_c = np.abs(ref.covariance).max()
    for size in (1, 7, 64, 256):
        chunks = (x[i : i + size] for i in range(0, len(x), size))  # a generator
        kl = KLExpansion.fit(chunks, t)
        assert kl.n_samples == len(x)
        np.testing.assert_allclose(kl.mean, ref.mean, rtol=1e-13)
        np.testing.assert_allclose(kl.covariance, ref.covariance, rtol=0, atol=1e-12 * scale_c)
        np.testing.assert_allclose(kl.eigenvalues, ref.eigenvalues, rtol=0, atol=1e-12 * ref.eigenvalues[0])
        np.testing.assert_allclose(kl.eigenfunctions[:, :6], ref.eigenfunctions[:, :6], atol=1e-9)
        np.testing.assert_allclose(kl.err(np.arange(20)), ref.err(np.arange(20)), atol=1e-12)
    # list of 2-D chunks of uneven size, and the explicit partial_fit/finalize protocol
    kl = KLExpansion.fit([x[:3], x[3:100], x[100:]], t)
    np.testing.assert_allclose(kl.covariance, ref.covariance, rtol=0, atol=1e-12 * scale_c)
    kl = KLExpansion(t)
    kl.partial_fit(x[:50]).partial_fit(np.empty((0, t.size))).partial_fit(x[50:])
    kl.finalize()
    np.testing.assert_allclose(kl.eigenvalues, ref.eigenvalues, rtol=0, atol=1e-12 * ref.eigenvalues[0])


def test_chunk_update_stable_for_large_offset():
    # Raw sum x x^T - n mean mean^T would lose all digits here; the pairwise update does not.
    x, t = lowrank_curves(ns=200, noise=0.0)
    x = x + 1e8
    kl = KLExpansion.fit((x[i : i + 13] for i in range(0, 200, 13)), t)
    c = np.cov(x - 1e8, rowvar=False)
    np.testing.assert_allclose(kl.covariance, c, rtol=0, atol=1e-6 * np.abs(c).max())


def test_partial_fit_invalidates_spectrum():
    x, t = lowrank_curves()
    kl = KLExpansion(t)
    with pytest.raises(NotFittedError, match="finalize"):
        kl.eigenvalues
    kl.partial_fit(x[:100]).finalize()
    lam100 = kl.eigenvalues.copy()
    kl.partial_fit(x[100:])
    with pytest.raises(NotFittedError, match="finalize"):
        kl.transform(x, 2)
    assert kl.n_samples == len(x)  # running moments stay available
    kl.finalize()
    assert not np.allclose(kl.eigenvalues[:3], lam100[:3])


# --------------------------------------------------------------------------- Eq. 14
def test_covariance_norm_curve_matches_direct():
    x, t = lowrank_curves(ns=120)
    ns = [120, 2, 10, 10, 57, 3]
    got = covariance_norm_curve(x, ns)
    want = [np.linalg.norm(np.cov(x[:n], rowvar=False), "fro") for n in ns]
    np.testing.assert_allclose(got, want, rtol=1e-12)
    got2 = covariance_norm_curve(x, np.array(ns, dtype=float), norm=2)
    want2 = [np.linalg.norm(np.cov(x[:n], rowvar=False), 2) for n in ns]
    np.testing.assert_allclose(got2, want2, rtol=1e-10)
    # trapezoid weights: the 2-norm is the leading KL eigenvalue
    lam1 = covariance_norm_curve(x, 57, norm=2, t=t, weights="trapezoid")
    np.testing.assert_allclose(lam1, KLExpansion.fit(x[:57], t).eigenvalues[0], rtol=1e-10)
    vals, rel = covariance_norm_curve(x, [10, 60, 120], return_relative=True)
    np.testing.assert_allclose(rel, np.abs(vals - vals[-1]) / vals[-1])
    assert rel[-1] == 0.0


# --------------------------------------------------------------------------- bad input
def test_curves_whose_covariance_overflows_are_named_before_the_moments_change():
    """Curves of magnitude 1e200 are finite, their squares are not: the error names the overflow, the value and its
    row (it failed inside numpy with 'array must not contain infs or NaNs'), and a streaming fit keeps its moments."""
    x, t = lowrank_curves(ns=20)
    huge = x * 1e200
    with pytest.raises(ValueError, match=r"^curves: the covariance overflows float64 .* the curves reach \|value\| = "
                                         r"\d.*e\+200 \(row \d+, point \d+\); rescale them"):
        KLExpansion.fit(huge, t)
    kl = KLExpansion(t).partial_fit(x[:10])
    mean, cov = kl.mean.copy(), kl.covariance.copy()
    with pytest.raises(ValueError, match=r"^chunk: the covariance overflows float64 .*\(row 20, point"):
        kl.partial_fit(np.vstack([x[10:], huge[:1]]))  # a merge that would overflow: rows counted across chunks
    np.testing.assert_array_equal(kl.mean, mean)
    np.testing.assert_array_equal(kl.covariance, cov)
    with pytest.raises(ValueError, match="covariance overflows"):
        covariance_norm_curve(huge, [5, 20])
    np.testing.assert_allclose(KLExpansion.fit(x * 1e150, t).eigenvalues[:3] / 1e300,
                               KLExpansion.fit(x, t).eigenvalues[:3], rtol=1e-9)  # large but representable: fine


def test_a_damaged_cache_of_the_covariance_helpers_is_repaired(tmp_path):
    """The helpers are compiled on first use (numba is not imported with cranelib); a truncated cache file of theirs
    is named in one warning, removed and rewritten (the generic repair every jitted call of cranelib goes through)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), PYTHONPATH=str(root))
    code = ("import sys, warnings, numpy as np, cranelib as cl; warnings.simplefilter('always'); "
            "assert 'numba' not in sys.modules; x = np.random.default_rng(1).standard_normal((5, 4)); "
            "print(repr(cl.KLExpansion.fit(x, np.arange(4.0)).covariance.sum()))")
    run = lambda: subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    first = run()
    assert first.returncode == 0 and "cranelib: compiling the covariance helpers, once: ~" in first.stderr, first.stderr
    nbc = [os.path.join(d, f) for d, _, fs in os.walk(tmp_path) for f in fs if f.endswith(".nbc")]
    assert len(nbc) == 1 and "covariance._mirror_upper" in nbc[0], nbc
    os.truncate(nbc[0], 30)
    second, third = run(), run()
    assert second.returncode == 0 and second.stdout == first.stdout, second.stderr
    assert second.stderr.count("numba's cache of cranelib was unreadable (UnpicklingError") == 1, second.stderr
    assert third.returncode == 0 and third.stdout == first.stdout and third.stderr == "", third.stderr


def test_bad_input_raises():
    x, t = lowrank_curves(ns=20)
    nt = t.size
    bad = x.copy()
    bad[2, 5] = np.nan
    with pytest.raises(ValueError, match="curves contains 1 NaN/inf"):
        KLExpansion.fit(bad, t)
    bad[2, 5] = np.inf
    with pytest.raises(ValueError, match="chunk contains"):
        KLExpansion(t).partial_fit(bad)
    with pytest.raises(ValueError, match=r"curves must be 2-D.*shape \(60,\)"):
        KLExpansion.fit(x[0], t)
    with pytest.raises(ValueError, match=rf"shape \(n, {nt}\) matching t.*\(20, 59\)"):
        KLExpansion.fit(x[:, :-1], t)
    with pytest.raises(ValueError, match="t must be strictly increasing"):
        KLExpansion.fit(x, t[::-1])
    with pytest.raises(ValueError, match=r"t must be 1-D"):
        KLExpansion.fit(x, t[None])
    with pytest.raises(ValueError, match="at least 2 curves.*n_samples = 1"):
        KLExpansion.fit(x[:1], t)
    with pytest.raises(ValueError, match="n_samples = 0"):
        KLExpansion.fit(iter([]), t)
    with pytest.raises(ValueError, match=r"curves chunk 1 must have shape \(n, 60\).*\(3, 59\)"):
        KLExpansion.fit(iter([x[:3], x[3:6, 1:]]), t)
    with pytest.raises(ValueError, match="weights = 'simpson' is invalid"):
        KLExpansion(t, weights="simpson")
    with pytest.raises(ValueError, match="weights must be finite and > 0"):
        KLExpansion(t, weights=-np.ones(nt))
    with pytest.raises(ValueError, match="curves must be real"):
        KLExpansion.fit(x + 0j, t)

    kl = KLExpansion.fit(x, t)
    assert kl.rank == 19
    with pytest.raises(ValueError, match=r"p = 20 is out of range.*rank = 19"):
        kl.transform(x, 20)
    with pytest.raises(ValueError, match=r"p = 2.5 is invalid"):
        kl.transform(x, 2.5)
    with pytest.raises(ValueError, match=r"p = -1 is out of range"):
        kl.err(-1)
    with pytest.raises(ValueError, match=r"p contains 25.*rank = 19"):
        kl.err([1, 25])
    with pytest.raises(ValueError, match=r"eta has p = 20 columns.*rank = 19"):
        kl.reconstruct(np.zeros((3, 20)))
    with pytest.raises(ValueError, match=r"eta contains 1 NaN"):
        kl.reconstruct(np.array([[np.nan, 0.0]]))
    with pytest.raises(ValueError, match=r"curves must have shape \(60,\)|curves must have shape \(n, 60\)"):
        kl.transform(np.zeros(5), 2)
    for tol in (0, 1, 1.5, -0.1):
        with pytest.raises(ValueError, match=rf"tol = {tol!r} is out of range.*0 < tol < 1"):
            kl.truncation_order(tol)
    with pytest.raises(ValueError, match="tol = 1e-300 is not reachable"):
        kl.truncation_order(1e-300)

    with pytest.raises(ValueError, match=r"ns_values contains 1, out of range.*2 <= Ns <= len\(curves\) = 20"):
        covariance_norm_curve(x, [1, 5])
    with pytest.raises(ValueError, match=r"ns_values contains 21"):
        covariance_norm_curve(x, [5, 21])
    with pytest.raises(ValueError, match=r"ns_values must be integers, got 2.5"):
        covariance_norm_curve(x, [2.5])
    with pytest.raises(ValueError, match=r"norm = 'nuc' is invalid"):
        covariance_norm_curve(x, [5], norm="nuc")
    with pytest.raises(ValueError, match=r"t is required for weights = 'trapezoid'"):
        covariance_norm_curve(x, [5], weights="trapezoid")
    with pytest.raises(ValueError, match=r"curves contains 1 NaN"):
        covariance_norm_curve(bad, [5])


def test_constant_process():
    t = np.linspace(0, 1, 5)
    kl = KLExpansion.fit(np.ones((4, 5)), t)
    assert kl.rank == 0 and np.all(kl.eigenvalues == 0)
    with pytest.raises(ValueError, match="zero variance"):
        kl.err(0)
    np.testing.assert_array_equal(kl.project(np.ones((2, 5)), 0), np.ones((2, 5)))


def test_from_moments_equals_the_fit_of_the_same_curves():
    """A KL built from streaming moments (merged in two parts) equals the KL fitted to all curves at once."""
    from cranelib.kl import MomentAccumulator

    rng = np.random.default_rng(4)
    t = np.linspace(0.0, 1.0, 41)
    curves = np.sin(np.outer(rng.normal(1, 0.2, 30), 3 * t)) + 0.1 * rng.normal(size=(30, 41))
    a, b = MomentAccumulator(t.size), MomentAccumulator(t.size)
    a.update(curves[:13])
    b.update(curves[13:])
    kl = KLExpansion.from_moments(a.merge(b), t)
    ref = KLExpansion.fit(curves, t)
    np.testing.assert_allclose(kl.eigenvalues[:5], ref.eigenvalues[:5], rtol=1e-10)
    np.testing.assert_allclose(kl.mean, ref.mean, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="moments hold curves of 41 points; the grid t has 40"):
        KLExpansion.from_moments(a, t[:40])
    with pytest.raises(ValueError, match="moments of type dict is invalid"):
        KLExpansion.from_moments({}, t)


def test_identical_curves_have_rank_zero_not_rounding_noise():
    # a KL of copies of one curve: the covariance is rounding only (eigenvalues ~1e-32 m^2 s), no variance
    t = np.linspace(0.0, 15.0, 1501)
    u = 0.2 * np.sin(np.pi * t / 15) + 0.01 * np.sin(7 * t) + 0.3
    for n, chunks in ((3, 1), (10, 2), (1000, 1), (1000, 3)):
        C = np.tile(u, (n, 1))
        kl = KLExpansion.fit(np.array_split(C, chunks) if chunks > 1 else C, t)
        assert kl.rank == 0 and np.all(kl.eigenvalues == 0), (n, chunks, kl.rank)
        with pytest.raises(ValueError, match="zero variance"):
            kl.err(0)
    # one curve that really differs, by far less than the curves' size, is seen
    C = np.tile(u, (10, 1))
    C[3] += 1e-9 * np.sin(2 * np.pi * t / 15)
    assert KLExpansion.fit(C, t).rank == 1

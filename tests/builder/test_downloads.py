"""The book's downloads (cranelib.book.downloads): what each file holds, and the site's size budget in the paper
profile, computed by the function that writes the downloads, on batches of the paper profile's own shapes."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from builder import downloads as dl
from cranelib.inputs.sampling import sample_inputs
from cranelib.physics import BatchResponse, CraneParams
from cranelib.physics.newmark import SCHEMES

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book"))
from builder import profiles, sources  # noqa: E402  (book/builder/)


def _batch(n, seed, scheme, base, sigma=0.1, rng=None):
    """A batch of the given shape with made-up (positive) curves: only the shapes matter for the sizes."""
    rng = rng or np.random.default_rng(0)
    t = np.linspace(0.0, base.t_end, base.n_steps + 1)
    X = sample_inputs(n, seed=seed, mean=base, sigma=sigma)
    u = rng.uniform(0.05, 0.3, size=(n, t.size))
    return BatchResponse(t=t, X=X, x=base.L / 2, displacement=u, velocity=None, acceleration=None, theta=None,
                         base=base, scheme=scheme, model="moving_mass", meta={"seed": seed, "sigma": sigma})


def _paper_batches():
    """The Monte Carlo batches the paper profile makes: every ``(n_samples, seed)`` of a chapter, in every scheme
    (chapters 3 and 9 also simulate the other scheme), on the grid of the profile's ``dt`` and ``n_modes``."""
    chapters = sources.toc_chapters(ROOT / "_toc.yml")
    declared = {Path(c).name: sources.declared_parameters(ROOT / f"{c}.ipynb") for c in chapters}
    _, params = profiles.resolve_profile("paper", declared)
    mc_chapters = [Path(c).name for c in chapters if "bu.monte_carlo(" in (ROOT / f"{c}.ipynb").read_text()]
    assert {"02_simulation", "03_kl_convergence"} <= set(mc_chapters)
    sizes = {(params[c]["n_samples"], params[c]["seed"], params[c].get("dt", 0.01), params[c].get("n_modes", 10))
             for c in mc_chapters}
    return [(n, seed, scheme, CraneParams(dt=dt, n_modes=m)) for n, seed, dt, m in sorted(sizes) for scheme in SCHEMES]


def test_paper_profile_downloads_stay_under_the_budget(tmp_path):
    specs = _paper_batches()
    assert specs and all(n == 1000 for n, *_ in specs), specs  # the paper's 1000 configurations
    batches = {f"mc-{i}.npz": _batch(*s) for i, s in enumerate(specs)}
    art = tmp_path / "artifacts"
    art.mkdir()
    for name in batches:
        (art / name).write_bytes(b"")  # write_downloads finds the batches by name; load() supplies them
    got = dl.write_downloads(art, tmp_path / "down", samples={(n, seed) for n, seed, *_ in specs},
                             load=lambda f: batches[f.name])
    assert len(got) == 2 * len(specs)
    data = dl.total_bytes(got)
    for d in got:
        assert d.size == (tmp_path / "down" / d.name).stat().st_size
    # the notebooks and the small files do not follow the Monte Carlo's shapes: their allowance (checked against
    # the quick build's measurement in tests/builder/test_book.py)
    total = data + dl.OTHER_ALLOWANCE_BYTES
    print(f"paper profile: {dl.size_words(data)} of Monte Carlo downloads + {dl.size_words(dl.OTHER_ALLOWANCE_BYTES)}"
          f" allowed for notebooks and small files = {dl.size_words(total)}")
    assert total < dl.BUDGET_BYTES, (data, total)


def test_each_download_says_what_it_holds(tmp_path):
    base = CraneParams()
    R = _batch(7, 11, "paper", base)
    got = dl.batch_downloads(R, tmp_path)
    npz, csv = got
    assert npz.name == "mc-paper-n7-seed11-displacement-f32.npz" and csv.name == "mc-paper-n7-seed11-qoi.csv"
    for d in got:
        for must in ("seed 11", "paper's Eq. (7)", "7 configurations"):
            assert must in d.what, (must, d.what)
    assert "float32, shape (7, 1501) in m" in npz.what
    with np.load(tmp_path / npz.name, allow_pickle=False) as z:
        assert z["displacement"].dtype == np.float32 and z["displacement"].shape == (7, 1501)
        np.testing.assert_allclose(z["displacement"], R.displacement, rtol=1e-7)
        np.testing.assert_array_equal(z["X"], R.X)
        meta = json.loads(str(z["meta"]))
    assert meta["scheme"] == "paper" and meta["seed"] == 11 and meta["shapes"]["displacement"] == [7, 1501]
    lines = (tmp_path / csv.name).read_text().splitlines()
    assert "paper's Eq. (7)" in lines[0] and "seed 11" in lines[0]
    assert lines[1] == "EI,m_b,m_c,m_p,l,u_max,t_max,u_static,daf"
    assert lines[2] == "# N·m²,kg/m,kg,kg,m,m,s,m,1"
    rows = np.loadtxt(tmp_path / csv.name, delimiter=",", comments="#", skiprows=2)
    assert rows.shape == (7, 9)
    np.testing.assert_allclose(rows[:, 5], R.displacement.max(axis=1), rtol=1e-8)
    np.testing.assert_allclose(rows[:, 8], rows[:, 5] / rows[:, 7], rtol=1e-7)


def test_batches_of_other_builds_are_not_offered(tmp_path):
    art = tmp_path / "artifacts"
    art.mkdir()
    batches = {"mc-a.npz": _batch(5, 1, "implicit", CraneParams()), "mc-b.npz": _batch(6, 2, "implicit", CraneParams())}
    for name in batches:
        (art / name).write_bytes(b"")
    (art / "results.json").write_text("{}")
    (art / "study-x.npz").write_bytes(b"x")  # study records are not downloads
    got = dl.write_downloads(art, tmp_path / "down", samples={(5, 1)}, load=lambda f: batches[f.name])
    assert [d.name for d in got] == ["mc-implicit-n5-seed1-displacement-f32.npz", "mc-implicit-n5-seed1-qoi.csv",
                                     "results.json"]
    assert "results.json <downloads/results.json>" in dl.downloads_list(got)


@pytest.mark.parametrize("size, words", [(512, "512 B"), (4570, "4.6 kB"), (188030, "188 kB"),
                                         (6_004_000, "6.0 MB"), (27_000_000, "27 MB")])
def test_size_words(size, words):
    assert dl.size_words(size) == words

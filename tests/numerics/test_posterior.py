"""The posterior machinery (numerics.posterior) on a linear toy with a known answer, and its first problem."""

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.stats

from mrptmd.base.errors import InputError
from mrptmd.cli import main
from mrptmd.validation.numerics import posterior


@dataclass(frozen=True)
class Linear:
    """y = a + b t + noise on 30 points; predictions a + b t at four more. Its posterior is known exactly: with the
    flat prior (bounds far away) and sigma marginalised (Jeffreys), a Student t of n - k degrees of freedom about
    the least-squares point with scale s^2 (A^T A)^-1."""

    seed: int = 1
    duplicate: bool = False  # a second copy of the intercept column: the data cannot fix the two apart

    def design(self):
        t = np.linspace(0.0, 1.0, 30)
        columns = [np.ones_like(t), t] + ([np.ones_like(t)] if self.duplicate else [])
        return np.column_stack(columns), np.column_stack([np.ones(4), [0.0, 0.5, 1.0, 3.0]])

    def build(self):
        a, b = self.design()
        y = a[:, :2] @ [0.3, -0.7] + 0.1 * np.random.default_rng(self.seed).standard_normal(a.shape[0])
        k = a.shape[1]
        best = np.linalg.lstsq(a, y, rcond=None)[0]
        return posterior.Problem(
            names=tuple(f"c{i}" for i in range(k)),
            low=np.full(k, -50.0),
            high=np.full(k, 50.0),
            residuals=lambda x: a @ x - y,
            predictions=lambda x: b @ x[:2],
            published_predictions=b @ [0.3, -0.7],
            best=best,
        )

    def analytic(self):
        a, b = self.design()
        problem = self.build()
        x = problem.best
        r = problem.residuals(x)
        dof = a.shape[0] - a.shape[1]
        scale = (r @ r) / dof * np.linalg.inv(a.T @ a)
        return x, scale, dof, b


def test_laplace_covariance_and_bands_are_the_analytic_ones_on_a_linear_model():
    toy = Linear()
    x, scale, _, b = toy.analytic()
    laplace = posterior.laplace(toy.build(), x)
    np.testing.assert_allclose(laplace.covariance, scale, rtol=1e-6)
    np.testing.assert_allclose(laplace.standard_errors, np.sqrt(np.diag(scale)), rtol=1e-6)
    np.testing.assert_allclose(np.diag(laplace.correlation), 1.0)
    assert laplace.correlation[0, 1] == pytest.approx(scale[0, 1] / np.sqrt(scale[0, 0] * scale[1, 1]), rel=1e-6)
    sd = np.sqrt(np.einsum("ij,jk,ik->i", b, scale, b))
    np.testing.assert_allclose(laplace.band_low, b @ x - 1.6448536 * sd, rtol=1e-6)
    np.testing.assert_allclose(laplace.band_high, b @ x + 1.6448536 * sd, rtol=1e-6)


def test_laplace_refuses_constants_the_data_do_not_fix():
    toy = Linear(duplicate=True)
    with pytest.raises(InputError, match=r"singular along c[02] \([+-]0.71\), c[02] \([+-]0.71\)$"):
        posterior.laplace(toy.build(), [0.1, -0.7, 0.2])


def test_the_sampled_posterior_is_the_analytic_student_t(tmp_path):
    toy = Linear()
    x, scale, dof, _ = toy.analytic()
    chain = posterior.sample(toy, 32, 250, tmp_path / "chain.h5", seed=3)  # the chain file costs ~ms per step
    draws = chain.chain[50:].reshape(-1, 2)
    sd = np.sqrt(np.diag(scale) * dof / (dof - 2))
    assert np.all(np.abs(draws.mean(axis=0) - x) < 0.15 * sd)
    np.testing.assert_allclose(draws.std(axis=0), sd, rtol=0.15)
    assert 0.3 < chain.acceptance.mean() < 0.9  # the stretch move on a 2-D t: about 0.6


def test_a_chain_resumed_is_the_chain_run_at_once(tmp_path):
    toy = Linear()
    lines = []
    first = posterior.sample(toy, 6, 10, tmp_path / "a.h5", seed=5)
    again = posterior.sample(toy, 6, 20, tmp_path / "a.h5", seed=5, progress=lines.append)
    once = posterior.sample(toy, 6, 20, tmp_path / "b.h5", seed=5)
    assert again.chain.shape == (20, 6, 2) and again.steps_run == 10
    np.testing.assert_array_equal(again.chain[:10], first.chain)
    np.testing.assert_array_equal(again.chain, once.chain)  # the stored random state continues too
    assert lines[0].startswith("continuing the stored chain of 10 steps")
    assert lines[-1].startswith("step 20 of 20: acceptance ")
    other = posterior.sample(toy, 6, 20, tmp_path / "c.h5", seed=6)
    assert not np.array_equal(other.chain, once.chain)


def test_a_stored_chain_of_another_problem_is_refused_by_name(tmp_path):
    toy = Linear()
    posterior.sample(toy, 6, 3, tmp_path / "a.h5", identity={"model": "one"})
    with pytest.raises(InputError, match=r"walkers: 6 -> 8"):
        posterior.sample(toy, 8, 5, tmp_path / "a.h5", identity={"model": "one"})
    with pytest.raises(InputError, match=r"model: 'one' -> 'two'"):
        posterior.sample(toy, 6, 5, tmp_path / "a.h5", identity={"model": "two"})
    (tmp_path / "junk.h5").write_text("not hdf5")
    with pytest.raises(InputError, match="not a chain file"):
        posterior.sample(toy, 6, 5, tmp_path / "junk.h5")
    with pytest.raises(InputError, match="walkers 3: allowed >= 4"):
        posterior.sample(toy, 3, 5, tmp_path / "b.h5")


def test_diagnostics_tell_mixed_walkers_from_walkers_in_two_modes():
    rng = np.random.default_rng(7)
    iid = rng.standard_normal((1000, 8, 1))
    mixed = posterior.diagnostics(iid, ["x"], acceptance=np.full(8, 0.4))["constants"]["x"]
    assert mixed["r_hat"] < 1.01
    assert mixed["ess_bulk"] > 5000 and mixed["ess_tail"] > 4000
    assert 0.7 < mixed["autocorr_time"] < 1.5
    split = iid + np.where(np.arange(8) < 4, 0.0, 10.0)[None, :, None]
    stuck = posterior.diagnostics(split, ["x"])["constants"]["x"]
    assert stuck["r_hat"] > 1.1
    short = posterior.diagnostics(iid[:3], ["x"])["constants"]["x"]
    assert short["r_hat"] is None and short["ess_bulk"] is None  # too short: said, not NaN


def test_bands_and_coverage_on_the_linear_model():
    toy = Linear()
    x, scale, dof, b = toy.analytic()
    rng = np.random.default_rng(11)
    draws = scipy.stats.multivariate_t(loc=x, shape=scale, df=dof, seed=rng).rvs(4000)
    problem = toy.build()
    center, sd = b @ x, np.sqrt(np.einsum("ij,jk,ik->i", b, scale, b))
    published = center + np.array([0.0, 0.5, 10.0, -10.0]) * sd  # inside, inside, far above, far below
    shifted = posterior.Problem(**{**problem.__dict__, "published_predictions": published})
    bands = posterior.predictive_bands(shifted, draws)
    t95 = scipy.stats.t.ppf(0.95, dof)
    np.testing.assert_allclose(bands.values[0], center - t95 * sd, atol=0.1 * sd.max())
    np.testing.assert_allclose(bands.values[-1], center + t95 * sd, atol=0.1 * sd.max())
    assert bands.inside.tolist() == [True, True, False, False] and bands.coverage == 0.5
    assert bands.samples == 4000 and bands.failed == 0


def test_a_dask_run_is_the_in_process_run(tmp_path):
    from distributed import Client, LocalCluster

    toy = Linear()
    alone = posterior.sample(toy, 8, 15, tmp_path / "alone.h5", seed=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            shared = posterior.sample(toy, 8, 15, tmp_path / "dask.h5", client=client, seed=2)
            bands = posterior.predictive_bands(toy, alone.chain[5:].reshape(-1, 2), client=client)
    np.testing.assert_array_equal(shared.chain, alone.chain)
    np.testing.assert_array_equal(shared.log_prob, alone.log_prob)
    np.testing.assert_array_equal(
        bands.values, posterior.predictive_bands(toy.build(), alone.chain[5:].reshape(-1, 2)).values
    )


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--model", "published", "--walkers", "4", "--steps", "2"], "--walkers 4: allowed >= 6 (twice the 3"),
        (["--model", "published", "--zeta-free", "--walkers", "6", "--steps", "2"], "--walkers 6: allowed >= 8"),
        (["--model", "published", "--walkers", "6", "--steps", "0"], "--steps 0: allowed >= 1"),
        (["--model", "torqe_scale", "--walkers", "6", "--steps", "2"], "--model torqe_scale: unknown model; did you"),
        (["--model", "published", "--walkers", "6", "--steps", "2", "--workers", "0"], "--workers 0: allowed 1-256"),
    ],
)
def test_calibrate_refuses_bad_model_form_input_naming_it_and_its_range(argv, message, tmp_path, capsys):
    argv = ["calibrate", "--family", "model_forms", *argv, "--out", str(tmp_path / "out"), "--records", str(tmp_path)]
    assert main(argv) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--model", "published", "--walkers", "6", "--steps", "2"], "--walkers 6: allowed >= 8 (twice the 4"),
        (["--model", "backlash_torque_scale", "--walkers", "12", "--steps", "2"], "allowed >= 14 (twice the 7"),
        (["--model", "bakclash", "--walkers", "12", "--steps", "2"], "did you mean 'backlash'"),
        (["--model", "published", "--zeta-free", "--walkers", "8", "--steps", "2"], "a mechanism always fits zeta_1"),
        (["--model", "published", "--walkers", "8", "--steps", "2", "--from-results", "nowhere"], "no mechanism_facts"),
        (["--model", "published", "--walkers", "8", "--steps", "2", "--seed", "-1"], "--seed -1: allowed 0-4294967295"),
        (["--model", "published", "--walkers", "8", "--steps", "2", "--seed", str(2**32)], "allowed 0-4294967295"),
        (["--model", "published", "--sampler", "nested", "--walkers", "8"], "--walkers and --steps are emcee's"),
        (["--model", "published", "--sampler", "nested", "--effective", "10"], "--effective 10: allowed 100-1000000"),
        (["--model", "published", "--sampler", "nested", "--live", "10"], "--live 10: allowed 50-20000"),
        (["--model", "published"], "--sampler emcee needs --walkers and --steps"),
        (["--model", "published", "--sampler", "nested", "--family", "model_forms"], "goes with --family mechanisms"),
    ],
)
def test_calibrate_refuses_bad_input_naming_it_and_its_range(argv, message, tmp_path, capsys):
    assert main(["calibrate", *argv, "--out", str(tmp_path / "out"), "--records", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_calibrate_refuses_a_missing_records_folder(tmp_path, capsys):
    argv = ["calibrate", "--model", "published", "--walkers", "8", "--steps", "2", "--out", str(tmp_path / "o")]
    assert main([*argv, "--records", str(tmp_path / "nowhere")]) == 2
    assert "nowhere (from --records) does not exist" in capsys.readouterr().err


def test_the_problem_is_the_model_form_studys_fit_and_judgement(some_records, records_folder):
    from mrptmd.validation.published.registry import load_published_tables
    from mrptmd.validation.studies import model_form_study as mfs
    from mrptmd.validation.studies.posterior_study import ModelFormProblem

    factory = ModelFormProblem("torque_scale", False, str(records_folder))
    problem = factory.build()
    x = np.log([0.8, 2.5, 1.3, 0.4, 0.03])
    candidate = next(c for c in mfs.CANDIDATES if c.name == "torque_scale")
    design, gain, device = mfs._unpack(x, candidate, mfs.SETTINGS[0], mfs.identification.identify()["f_1_hz"])
    verdict = mfs.judge({"design": design, "gain": gain, "device": device}, some_records, load_published_tables())
    fitted = [r for r in verdict["rows"] if r["role"] == "fitted"]
    predicted = [r for r in verdict["rows"] if r["role"] == "prediction"]
    np.testing.assert_allclose(problem.residuals(x), [np.log(r["ours"] / r["published"]) for r in fitted], rtol=1e-12)
    np.testing.assert_allclose(np.exp(problem.predictions(x)), [r["ours"] for r in predicted], rtol=1e-12)
    np.testing.assert_allclose(np.exp(problem.published_predictions), [r["published"] for r in predicted])
    assert len(fitted) == 40 and len(predicted) == 80


def test_calibrate_end_to_end_resumes_and_refuses_another_chain(records_folder, tmp_path, capsys):
    import json

    import pandas as pd

    out = tmp_path / "post"

    def calibrate(steps, walkers):
        given = ["--model", "published", "--steps", str(steps), "--walkers", str(walkers), "--out", str(out)]
        return main(["calibrate", "--family", "model_forms", *given, "--records", str(records_folder)])

    assert calibrate(2, 6) == 0
    first = json.loads((out / "posterior_facts.json").read_text())
    assert first["steps"] == 2 and first["walkers"] == 6 and 0 <= first["coverage"] <= 1
    assert calibrate(3, 6) == 0
    err = capsys.readouterr().err
    assert "continuing the stored chain of 2 steps" in err and "step 3 of 3" in err
    bands = pd.read_csv(out / "posterior_bands.csv")
    assert len(bands) == 80 and set(bands["record"]) == {"elcentro", "mexico"}
    assert list(pd.read_csv(out / "posterior_diagnostics.csv")["constant"]) == [
        "log f_factor",
        "log first_storey_ratio",
        "log gain",
    ]
    assert calibrate(3, 8) == 2
    assert "walkers: 6 -> 8" in capsys.readouterr().err


def test_calibrate_samples_a_mechanism_around_its_fit(records_folder, tmp_path, capsys, monkeypatch):
    import json

    monkeypatch.chdir(tmp_path)  # outside the checkout: no build/results to start from unless one is given
    monkeypatch.delenv("MRPTMD_PROJECT", raising=False)

    import pandas as pd

    out = tmp_path / "mechanism"
    argv = ["calibrate", "--model", "published", "--walkers", "8", "--steps", "2", "--out", str(out)]
    # A results folder whose mechanism study fitted the model: the chain starts around that fit, not a fit of its own.
    results = tmp_path / "results"
    results.mkdir()
    names = ["f_factor", "first_storey_ratio", "zeta_1", "gain"]
    fitted = dict(zip(names, np.log([0.755, 2.9, 0.0035, 1.14]).tolist(), strict=True))
    (results / "mechanism_facts.json").write_text(
        json.dumps({"optima": {"published": fitted}, "costs": {"published": 98.3}})
    )
    assert main([*argv, "--records", str(records_folder), "--from-results", str(results)]) == 0
    assert "starting around the mechanism study's fit" in capsys.readouterr().err
    out = tmp_path / "mechanism_own"
    argv[-1] = str(out)
    assert main([*argv, "--records", str(records_folder), "--from-results", str(results / "..")]) == 2
    assert main([*argv, "--records", str(records_folder)]) == 0
    facts = json.loads((out / "posterior_facts.json").read_text())
    assert facts["identity"]["family"] == "mechanisms" and facts["constants"][-1] == "log gain"
    assert len(pd.read_csv(out / "posterior_bands.csv")) == 80
    assert "least-squares cost" in capsys.readouterr().err


def test_the_report_includes_the_chains_beside_the_results(tmp_path):
    """A calibrate folder beside the results is found and summarised; a converged one says so, a short one says not."""
    import json

    import pandas as pd

    from mrptmd.reports.document import Document
    from mrptmd.reports.posterior_section import add_posterior_section, posterior_folders

    (tmp_path / "results").mkdir()
    for name, r_hat in (("posterior_short", 1.8), ("posterior_long", 1.004)):
        folder = tmp_path / name
        folder.mkdir()
        facts = {"model": name, "walkers": 8, "steps": 40, "discarded": 10, "acceptance": 0.4, "band_samples": 3}
        facts |= {"coverage": 0.5, "runs_per_second": 12.0}
        (folder / "posterior_facts.json").write_text(json.dumps(facts))
        pd.DataFrame({"constant": ["log a"], "r_hat": [r_hat], "ess_bulk": [50.0]}).to_csv(
            folder / "posterior_diagnostics.csv", index=False
        )
        bands = {"published": [1.0, 2.0], "q05": [0.5, 2.5], "q50": [0.9, 3.0], "q95": [1.5, 3.5], "inside": [1, 0]}
        pd.DataFrame(bands).to_csv(folder / "posterior_bands.csv", index=False)
    found = posterior_folders(tmp_path / "results")
    assert [f.name for f in found] == ["posterior_long", "posterior_short"]
    doc = Document("t")
    add_posterior_section(doc, found, tmp_path / "figures")
    text = " ".join(t for kind, t in doc.prose() if kind == "paragraph")
    assert "posterior_long: 8 walkers x 40 steps" in text and "converged by R-hat" in text
    assert "not converged (R-hat up to 1.80" in text and "hold 50 % of the judged" in text
    doc.to_html()
    assert len(list((tmp_path / "figures").glob("posterior_bands_*.png"))) == 2


def test_sample_refuses_a_seed_numpy_cannot_take(tmp_path):
    with pytest.raises(InputError, match="seed -1: allowed 0-4294967295"):
        posterior.sample(Linear(), 8, 2, tmp_path / "chain.h5", seed=-1)
    assert not (tmp_path / "chain.h5").exists()


def test_a_nested_posterior_runs_twice_and_says_whether_it_converged(records_folder, tmp_path):
    """A budget far below the targets: the files, the between-run R-hat and an honest "not converged"."""
    import pandas as pd

    from mrptmd.validation.numerics.evidence import EvidenceSettings
    from mrptmd.validation.studies import posterior_study

    factory = posterior_study.MechanismPosterior("published", str(records_folder))
    settings = EvidenceSettings(live=20, effective=40, batch=20, max_calls=200)  # stops at its budget
    facts = posterior_study.run_nested_posterior(factory, tmp_path, settings, (0, 1), log=lambda *_: None, band_draws=4)
    diagnostics = pd.read_csv(tmp_path / "posterior_diagnostics.csv")
    assert list(diagnostics["constant"]) == list(facts["constants"]) and len(diagnostics) == 4
    assert (diagnostics["r_hat"] > 0).all() and (diagnostics["q05"] <= diagnostics["q95"]).all()
    assert facts["effective_sample"] < posterior_study.ESS_TARGET and facts["converged"] is False
    assert len(facts["log_evidence"]) == 2 and facts["likelihood_calls"] > 0
    predictive = pd.read_csv(tmp_path / "posterior_predictive.csv")
    assert len(predictive) == 80 and 0 <= facts["coverage"] <= 1
    assert set(facts["predictive"]["per_table"]) == {"Table 1", "Table 2", "Table 3", "Table 4"}

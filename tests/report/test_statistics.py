"""The report's statistics: ANOVA and tests with too few trials, pairwise tests on the pooled error."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from sa_qd_master.report import statistics as rp


def test_statistics_with_too_few_trials():
    df = pd.DataFrame({"algorithm": ["a", "b", "a", "b"], "space": ["x", "x", "y", "y"], "qd": [1.0, 2, 3, 4]})
    res = rp.two_way_anova(df, "qd")
    assert not res.ok and "not enough trials for ANOVA" in res.reason
    assert rp.simple_main_effects(df, "qd")[0]["reason"].startswith("not enough trials")
    assert all(r["reason"] == "not enough trials" for r in rp.pairwise_tests(df, "qd", ["a", "b"]))


def test_pairwise_tests_use_the_pooled_error_of_the_cell_means_model():
    """Each pair's t and p equal statsmodels' contrast of two cell means in the OLS model
    ``qd ~ algorithm:space`` (pooled residual variance, df = trials - cells)."""
    import statsmodels.formula.api as smf

    df = pd.DataFrame({"algorithm": ["a", "a", "b", "b", "c", "c"] * 2,
                       "space": ["x"] * 6 + ["y"] * 6,
                       "qd": [1.0, 3, 5, 7, 2, 2.5, 0, 2, 4, 4.5, 9, 8]})
    rows = rp.pairwise_tests(df, "qd", ["a", "b", "c"])
    assert len(rows) == 6 and all(r["df"] == 6 for r in rows)
    model = smf.ols("qd ~ C(algorithm):C(space) - 1", data=df).fit()
    names = list(model.params.index)
    for r in rows:
        contrast = np.zeros(len(names))
        contrast[names.index(f"C(algorithm)[{r['a']}]:C(space)[{r['space']}]")] = 1.0
        contrast[names.index(f"C(algorithm)[{r['b']}]:C(space)[{r['space']}]")] = -1.0
        ref = model.t_test(contrast)
        assert r["t"] == pytest.approx(float(np.squeeze(ref.tvalue)), rel=1e-9)
        assert r["p"] == pytest.approx(float(np.squeeze(ref.pvalue)), rel=1e-9)
        assert r["p_bonf"] == pytest.approx(min(1.0, 6 * r["p"]), rel=1e-9)

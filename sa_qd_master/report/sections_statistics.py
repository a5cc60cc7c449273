"""Section 2, the statistical analysis: two-way ANOVA, simple main effects, pairwise tests."""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

from sa_qd_master.report.context import ReportContext
from sa_qd_master.report.document import fmt_f, fmt_p, p_relation
from sa_qd_master.report.paper import PAPER_ANOVA, SPACE_TITLES
from sa_qd_master.report.statistics import ALPHA, pairwise_tests, simple_main_effects, two_way_anova

__all__ = ["section_stats"]


def _frame(ctx: ReportContext) -> pd.DataFrame:
    """One row per finished trial of the main experiment: space, algorithm, trial, qd, coverage [%]."""
    recs = []
    for (label, alg, policy), rs in ctx.cells.items():
        for r in rs:
            m = ctx.metrics[str(r.path)]
            recs.append({"space": label, "algorithm": alg if policy == "ho" else f"{alg}[{policy}]",
                         "trial": r.trial, "qd": m["qd_score"], "coverage": 100 * m["coverage"]})
    return pd.DataFrame(recs, columns=["space", "algorithm", "trial", "qd", "coverage"])


def section_stats(ctx: ReportContext) -> None:
    d = ctx.doc
    df = _frame(ctx)
    order = [a if p == "ho" else f"{a}[{p}]" for a, p in ctx.rows]
    d(f"**Paper**: two-way ANOVA, {PAPER_ANOVA}; simple main effects with Bonferroni correction: MAP-Elites "
      "above CMA-ES and random search in QD-score and coverage (p < 0.001 in all comparisons).", "")
    if df.empty:
        d("No finished run of the main experiment: not enough trials for ANOVA.", "")
        return
    ctx.data["stats"] = {}
    for metric, title in (("qd", "QD-score"), ("coverage", "coverage [%]")):
        d(f"### {title}", "")
        res = two_way_anova(df, metric)
        stats_json: dict[str, Any] = {"anova": res.rows if res.ok else res.reason}
        if res.ok:
            d(f"Two-way ANOVA ({title} ~ algorithm x behaviour space, type II sums of squares):", "")
            resid = next((r["df"] for r in res.rows if r["source"] == "residual"), float("nan"))
            d.table(["source", "sum of squares", "df", "F", "p"],
                    [[r["source"], f"{r['sum_sq']:.4g}", f"{r['df']:.0f}",
                      (f"F({r['df']:.0f},{resid:.0f}) = {fmt_f(r['F'])}" if r["source"] != "residual" else "-"),
                      fmt_p(r["p"]) if r["source"] != "residual" else "-"] for r in res.rows])
        else:
            d(f"Two-way ANOVA: {res.reason}.", "")
        paper_algs = ("map-elites", "cma-es", "random")
        sub = df[df["algorithm"].isin(paper_algs)]
        if res.ok and set(df["algorithm"]) - set(paper_algs) and sub["algorithm"].nunique() >= 2:
            res3 = two_way_anova(sub, metric)
            stats_json["anova_paper_algorithms"] = res3.rows if res3.ok else res3.reason
            inter = next((r for r in res3.rows if r["source"] == "algorithm x space"), None) if res3.ok else None
            resid3 = next((r["df"] for r in res3.rows if r["source"] == "residual"), float("nan")) if res3.ok \
                else float("nan")
            main = next((r for r in res3.rows if r["source"] == "algorithm"), None) if res3.ok else None
            d("The same ANOVA on the paper's algorithms only (" + ", ".join(paper_algs) + "): "
              + (f"algorithm F({main['df']:.0f},{resid3:.0f}) = {fmt_f(main['F'])}, p {p_relation(main['p'])}; "
                 f"interaction algorithm x space F({inter['df']:.0f},{resid3:.0f}) = {fmt_f(inter['F'])}, "
                 f"p {p_relation(inter['p'])}." if inter is not None and main is not None
                 else f"{res3.reason}."), "")
        sme = simple_main_effects(df, metric)
        stats_json["simple_main_effects"] = sme
        d("Simple main effects of the algorithm within each behaviour space (one-way ANOVA):", "")
        d.table(["behaviour space", "algorithms", "trials", "F", "p"],
                [[SPACE_TITLES.get(r["space"], r["space"]), str(r["k"]), str(r["n"]),
                  (f"F({r['df1']},{r['df2']}) = {fmt_f(r['F'])}" if not r["reason"] else r["reason"]),
                  fmt_p(r["p"])] for r in sme])
        pw = pairwise_tests(df, metric, order)
        stats_json["pairwise"] = pw
        n_tests = sum(1 for r in pw if math.isfinite(r["p"]))
        d(f"Pairwise t-tests on the pooled within-cell error of the two-way model, Bonferroni-corrected "
          f"over the {n_tests} tests of {title} (a pair differs when the corrected p < {ALPHA}):", "")
        d.table(["behaviour space", "pair (A vs B)", "mean A - mean B", "t (df)", "p", "p Bonferroni", "differs"],
                [[SPACE_TITLES.get(r["space"], r["space"]), f"{r['a']} vs {r['b']}", f"{r['diff']:.2f}",
                  (f"{fmt_f(r['t'])} ({r['df']:.0f})" if not r["reason"] else r["reason"]),
                  fmt_p(r["p"]), fmt_p(r["p_bonf"]),
                  ("yes: " + (f"{r['a']} > {r['b']}" if r["diff"] > 0 else f"{r['b']} > {r['a']}"))
                  if r["differs"] else "no"] for r in pw])
        differs = [r for r in pw if r["differs"]]
        if differs:
            d("Pairs that differ: " + "; ".join(
                f"{SPACE_TITLES.get(r['space'], r['space'])}: "
                + (f"{r['a']} > {r['b']}" if r["diff"] > 0 else f"{r['b']} > {r['a']}")
                + f" (p {p_relation(r['p_bonf'])})" for r in differs) + ".", "")
        else:
            d("No pair differs after the correction.", "")
        # The paper's hypothesis, checked on these runs.
        me_rows = [r for r in pw if "map-elites" in (r["a"], r["b"]) and
                   ({r["a"], r["b"]} & {"cma-es", "random"})]
        if me_rows:
            wins = sum(1 for r in me_rows if (r["diff"] > 0) == (r["a"] == "map-elites"))
            sig = sum(1 for r in me_rows if r["differs"] and (r["diff"] > 0) == (r["a"] == "map-elites"))
            d(f"Hypothesis (MAP-Elites above CMA-ES and random search), {title}: MAP-Elites has the higher mean "
              f"in {wins} of {len(me_rows)} comparisons, significantly (Bonferroni) in {sig}.", "")
        ctx.data["stats"][metric] = stats_json

"""The ask/tell algorithms directly (no run dir): ids, budget, sync/async, determinism."""

from __future__ import annotations

import collections
import pickle

import numpy as np
import pytest

from sa_qd_master.runs.config import RunConfig
from sa_qd_master.search.base import Search
from sa_qd_master.search.cma_es import CMAES
from sa_qd_master.search.map_elites import MapElites
from sa_qd_master.search.random_search import RandomSearch
from sa_qd_master.search.spaces import make_space

ALGORITHMS = ["map-elites", "cma-es", "random", "cma-me", "cma-mae", "cma-mae-lab"]
SYNC = ["cma-es", "random", "cma-me", "cma-mae", "cma-mae-lab"]


def toy(params: np.ndarray, n_goals: int) -> tuple[float, np.ndarray]:
    """Cheap stand-in for an episode: the paper's BC1/BC2 from the params and a smooth
    time-to-completion-like objective in [2, 10] s."""
    g = params[: 2 * n_goals].reshape(n_goals, 2)
    d = params[2 * n_goals:]
    bc1 = min(np.linalg.norm(g[0] - g[i]) for i in range(1, n_goals))
    bc2 = float(np.sqrt(np.sum(d**2)))
    f = 2.0 + 8.0 * np.exp(-(bc1**2 + (bc2 - 0.05) ** 2) / 0.005)
    return float(f), np.array([bc1, bc2])


def drive(search, *, batch=8, order="fifo", seed=0):
    """Ask up to ``batch`` in flight; tell in FIFO or shuffled order. Returns issued ids."""
    rng = np.random.default_rng(seed)
    inflight: dict[int, np.ndarray] = {}
    issued = []
    while not search.done():
        for eval_id, p in search.ask(batch - len(inflight)):
            issued.append(eval_id)
            inflight[eval_id] = p
        assert inflight, "search stalled"
        ids = sorted(inflight)
        pick = ids[0] if order == "fifo" else ids[rng.integers(len(ids))]
        f, m = toy(inflight.pop(pick), search.space.n_goals)
        search.tell(pick, f, m)
    return issued


def build(alg: str, budget: int = 200, seed: int = 1):
    return RunConfig(algorithm=alg, evaluations=budget, seed=seed).make_search()


def archive_rows(archive) -> list[tuple]:
    d = archive.data()
    order = np.argsort(d["index"])
    return [(int(d["index"][i]), int(d["eval_id"][i]), float(d["objective"][i]),
             tuple(d["solution"][i])) for i in order]


@pytest.mark.parametrize("alg", ALGORITHMS)
def test_exact_budget_unique_consecutive_ids(alg):
    s = build(alg, budget=157)  # 157: not a multiple of any generation / batch size
    assert isinstance(s, Search)
    issued = drive(s)
    assert issued == list(range(157))
    assert s.n_issued == s.n_told == 157 and s.done()
    assert s.ask(10) == []
    assert len(s.archive) > 0
    assert {row[1] for row in archive_rows(s.archive)} <= set(range(157))


@pytest.mark.parametrize("alg", ALGORITHMS)
def test_params_in_bounds_and_readonly(alg):
    s = build(alg, budget=120)
    enc = s.space.encoding
    seen = []
    while not s.done():
        batch = s.ask(50)
        for i, p in batch:
            assert enc.in_bounds(p) and p.shape == (enc.dim,) and not p.flags.writeable
            seen.append(i)
        for i, p in batch:
            s.tell(i, *toy(p, 2))
    assert seen == list(range(120))


@pytest.mark.parametrize("alg", SYNC)
def test_sync_same_seed_same_archive_any_tell_order(alg):
    a, b = build(alg, seed=5), build(alg, seed=5)
    drive(a, order="fifo")
    drive(b, order="shuffle", seed=9)
    assert archive_rows(a.archive) == archive_rows(b.archive)
    c = build(alg, seed=6)
    drive(c)
    assert archive_rows(a.archive) != archive_rows(c.archive)


def test_map_elites_same_seed_same_tell_order_same_archive():
    a, b = build("map-elites", seed=2), build("map-elites", seed=2)
    drive(a, batch=1)
    drive(b, batch=1)
    assert archive_rows(a.archive) == archive_rows(b.archive)


def test_cma_es_waits_for_generation():
    s = build("cma-es", budget=100)
    first = s.ask(5) + s.ask(100)
    assert [i for i, _ in first] == list(range(12))  # lambda = 12
    assert s.ask(10) == []  # synchronous: waits for the generation
    for i, p in first[:-1]:
        s.tell(i, *toy(p, 2))
    assert s.ask(10) == []
    s.tell(first[-1][0], *toy(first[-1][1], 2))
    assert [i for i, _ in s.ask(100)] == list(range(12, 24))


@pytest.mark.parametrize("alg", ["cma-me", "cma-mae"])
def test_emitters_release_batch_then_wait(alg):
    s = RunConfig(algorithm=alg, evaluations=100, seed=0).with_overrides(
        {"emitters.n_emitters": 2, "emitters.batch_size": 6}).make_search()
    batch = s.ask(100)
    assert len(batch) == 12 and s.ask(1) == []
    for i, p in batch:
        s.tell(i, *toy(p, 2))
    assert len(s.ask(100)) == 12


def test_map_elites_async_and_waits_only_when_archive_empty():
    s = MapElites(space=make_space("distance-variation"), budget=500, seed=0, n_init=10)
    first = s.ask(25)
    assert len(first) == 10  # n_init uniform, then nothing to mutate yet
    assert s.ask(5) == []
    s.tell(first[0][0], *toy(first[0][1], 2))
    assert len(s.ask(30)) == 30  # steady state: as many as asked


def test_map_elites_mutation_scale():
    s = MapElites(space=make_space("distance-variation"), budget=5000, seed=0, n_init=1)
    (i, p0), = s.ask(1)
    s.tell(i, 5.0, np.array([0.1, 0.05]))
    children = np.array([p for _, p in s.ask(4000)])
    diff = children - p0
    std = diff.std(axis=0)
    # sigma 0.01 m on the 4 goal coordinates, 0.005 m on the 5 disturbances; p0 is a
    # single uniform draw, so only truncation near a bound can shrink the spread.
    assert np.all(std[:4] < 0.0102) and np.all(std[:4] > 0.006)
    assert np.all(std[4:] < 0.0052) and np.all(std[4:] > 0.003)


@pytest.mark.parametrize("alg", ALGORITHMS)
def test_ask_split_invariance(alg):
    """ask(a) + ask(b) == ask(a + b) without tells in between (what resume relies on)."""
    a, b = build(alg, budget=300, seed=3), build(alg, budget=300, seed=3)
    for _ in range(6):
        pa = a.ask(3) + a.ask(4) + a.ask(1)
        pb = b.ask(8)
        assert [i for i, _ in pa] == [i for i, _ in pb]
        for (_, x), (_, y) in zip(pa, pb, strict=True):
            np.testing.assert_array_equal(x, y)
        for i, x in pa:
            a.tell(i, *toy(x, 2))
            b.tell(i, *toy(x, 2))


@pytest.mark.parametrize("alg", ALGORITHMS)
def test_pickle_round_trip_continues_identically(alg):
    a = build(alg, budget=150, seed=4)
    q = collections.deque()
    for _ in range(40):
        q.extend(a.ask(2))
        i, p = q.popleft()
        a.tell(i, *toy(p, 2))
    b = pickle.loads(pickle.dumps(a))
    assert b.pending.keys() == a.pending.keys()
    for s in (a, b):
        pend = collections.deque(sorted(s.pending.items()))
        while not s.done():
            pend.extend(s.ask(3))
            i, p = pend.popleft()
            s.tell(i, *toy(p, 2))
    assert archive_rows(a.archive) == archive_rows(b.archive)


def test_state_dict_round_trip():
    a = build("cma-es", budget=60, seed=1)
    drive(a)
    b = build("cma-es", budget=60, seed=99)
    b.load_state_dict(a.state_dict())
    assert archive_rows(a.archive) == archive_rows(b.archive)
    with pytest.raises(ValueError, match="class"):
        build("random").load_state_dict(a.state_dict())


def test_tell_errors():
    s = RandomSearch(space=make_space("distance-variation"), budget=5, seed=0)
    (i, _), = s.ask(1)
    with pytest.raises(RuntimeError, match="never issued"):
        s.tell(3, 1.0, np.zeros(2))
    with pytest.raises(ValueError, match=r"expected shape \(2,\)"):
        s.tell(i, 1.0, np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        s.tell(i, float("nan"), np.zeros(2))
    s.tell(i, 1.0, np.zeros(2))
    with pytest.raises(RuntimeError, match="already told"):
        s.tell(i, 1.0, np.zeros(2))
    with pytest.raises(ValueError, match="max_n"):
        s.ask(-1)
    with pytest.raises(ValueError, match="budget"):
        RandomSearch(space=make_space("distance-variation"), budget=0, seed=0)


def test_map_elites_coverage_beats_random():
    """Behaviour-space distortion: uniform params crowd the middle of BC1 x BC2."""
    covs = {}
    for alg in ("map-elites", "random"):
        s = build(alg, budget=5000, seed=0)
        drive(s, batch=1)
        covs[alg] = s.archive.stats.coverage
    assert covs["map-elites"] > covs["random"] + 0.03, covs


def test_cma_es_bipop_restarts_and_popsize():
    # A flat objective stops every run quickly (pycma's tolflatfitness) -> many restarts.
    s = CMAES(space=make_space("distance-variation"), budget=1500, seed=0)
    popsizes = []
    while not s.done():
        batch = s.ask(10_000)
        if s.es is not None:
            popsizes.append(s.es.popsize)
        for i, p in batch:
            s.tell(i, 10.0, toy(p, 2)[1])
    regimes = [r["regime"] for r in s.runs]
    assert s.restart_count >= 3 and "large" in regimes and regimes[0] == "small"
    large = [r["popsize"] for r in s.runs if r["regime"] == "large"]
    assert large == [12 * 2 ** (k + 1) for k in range(len(large))]  # doubles each restart
    assert popsizes[0] == 12


def test_cma_es_ipop_doubles():
    s = CMAES(space=make_space("distance-variation"), budget=600, seed=0, restarts="ipop")
    while not s.done():
        for i, p in s.ask(10_000):
            s.tell(i, 10.0, toy(p, 2)[1])
    assert [r["popsize"] for r in s.runs] == [12 * 2**k for k in range(len(s.runs))]


def test_cma_es_reference_restarts_from_the_first_best_and_doubles():
    """restarts="reference" (the authors' CMA_ES_Algorithm): first mean at the box centre,
    each restart from the first evaluation with the highest objective, lambda doubling,
    a run ended by flat parent fitness."""
    space = make_space("distance-variation")
    enc = space.encoding
    s = CMAES(space=space, budget=12 + 24 + 48 + 96, seed=0, restarts="reference")
    starts, told = [], []
    while not s.done():
        batch = s.ask(10_000)
        if s.es is not None and (not starts or starts[-1][0] is not s.es):
            starts.append((s.es, np.asarray(s.es.x0).copy()))
        for i, p in batch:
            # flat parents in every generation: 7 of the first 12 take 11 s (the top 6 tie),
            # everything else 10 s
            v = 11.0 if len(told) < 12 and len(told) % 2 == 1 else 10.0
            v = 11.0 if len(told) == 0 else v
            told.append((i, np.asarray(p).copy(), v))
            s.tell(i, v, toy(p, 2)[1])
    assert [r["popsize"] for r in s.runs] == [12, 24, 48, 96]
    assert all("flat_parent_fitness" in r["stop"] for r in s.runs)
    np.testing.assert_allclose(starts[0][1], (enc.lower + enc.upper) / 2)
    first_best = next(p for _, p, v in told if v == 11.0)  # strict ">": later ties never replace it
    for _, x0 in starts[1:]:
        np.testing.assert_array_equal(x0, first_best)


def test_cma_es_reference_runs_on_while_parents_differ():
    # Distinct objectives: the parents' fitness is never flat, so the first run goes on.
    s = CMAES(space=make_space("distance-variation"), budget=600, seed=0, restarts="reference")
    drive(s)
    assert s.restart_count == 0 and s.es is not None and s.es.popsize == 12


def test_cma_es_reference_round_trip_continues_identically():
    """A checkpoint taken between restarts of the reference rule resumes identically."""
    def objective(p):
        return round(toy(p, 2)[0])  # coarse: flat parents -> restarts

    a = CMAES(space=make_space("distance-variation"), budget=3000, seed=2, restarts="reference")
    while a.restart_count < 2:
        for i, p in a.ask(10_000):
            a.tell(i, objective(p), toy(p, 2)[1])
    b = pickle.loads(pickle.dumps(a))
    for s in (a, b):
        while not s.done():
            for i, p in s.ask(10_000):
                s.tell(i, objective(p), toy(p, 2)[1])
    assert a.restart_count > 2
    assert [r["popsize"] for r in a.runs] == [r["popsize"] for r in b.runs]
    assert archive_rows(a.archive) == archive_rows(b.archive)


def test_cma_es_rejects_unknown_restart_rule():
    with pytest.raises(ValueError, match="restarts"):
        CMAES(space=make_space("distance-variation"), budget=10, seed=0, restarts="random")


def test_cma_mae_uses_result_archive():
    s = build("cma-mae", budget=120, seed=0)
    drive(s)
    assert s.archive is s.scheduler.result_archive
    assert s.archive is not s.scheduler.archive
    assert s.scheduler.archive.learning_rate == 0.01
    # Every evaluation reaches the result archive: best objective there >= any told.
    assert s.archive.stats.obj_max >= s.scheduler.archive.stats.obj_max - 1e-12


def test_cma_mae_lab_is_the_labs_settings_over_the_run_config():
    s = RunConfig(algorithm="cma-mae-lab", evaluations=400, seed=2).with_overrides(
        {"emitters.n_emitters": 3, "emitters.learning_rate": 0.5}).make_search()
    assert s.name == "cma-mae-lab" and s.batch_len == 8 * 37
    assert s._main_archive.learning_rate == pytest.approx(0.1)
    first = [p for _, p in s.ask(8 * 37)]
    centre = (s.space.encoding.lower + s.space.encoding.upper) / 2
    # every emitter starts at the box's centre with sigma0 0.01: the first batch lies near it
    assert np.max(np.abs(np.mean(first, axis=0) - centre)) < 0.01

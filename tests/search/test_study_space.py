"""The paper's study files are the named spaces: the same space, and fixed-seed searches from
either bit-identical (real episodes, in-process)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sa_qd_master.runs.config import ConfigError, RunConfig
from sa_qd_master.runs.local_evaluator import InProcessEvaluator
from sa_qd_master.runs.search_loop import run_search
from sa_qd_master.search import spaces
from sa_qd_master.search.study_space import STUDIES_DIR, STUDY_ALIASES, StudyEncoding, alias_study, space_from_study
from sa_qd_worker.sim.episode import evaluate_scenario
from sa_qd_worker.sim.study import parse_study

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "studies"
ALIASES = sorted(STUDY_ALIASES)


def test_examples_are_the_packaged_files() -> None:
    for name in STUDY_ALIASES.values():
        assert (EXAMPLES / name).read_bytes() == (STUDIES_DIR / name).read_bytes()


@pytest.mark.parametrize(("space", "goals"), ALIASES)
def test_alias_file_is_the_named_space(space: str, goals: int) -> None:
    study = alias_study(space, goals)
    named = spaces.make_space(space, goals=goals)
    from_file = space_from_study(study)
    general = StudyEncoding(study)
    assert from_file.name == named.name and from_file.measures == named.measures
    assert from_file.n_goals == named.n_goals and type(from_file.encoding) is type(named.encoding)
    for enc in (from_file.encoding, general):
        assert enc.names == named.encoding.names
        for a in ("lower", "upper", "env_mask"):
            assert np.array_equal(getattr(enc, a), getattr(named.encoding, a))
    rng = np.random.default_rng(0)
    for _ in range(200):  # the general encoding makes the same scenarios
        p = rng.uniform(named.encoding.lower, named.encoding.upper)
        assert general.to_scenario(p) == named.to_scenario(p)
    assert study.unsupported() == []


def _evaluations(run: Path) -> list[dict]:
    keys = ("id", "params", "scenario", "assessment", "measures", "reached", "collided", "outcome")
    return [{k: json.loads(line).get(k) for k in keys} for line in (run / "evaluations.jsonl").read_text().splitlines()]


#: (space, goals, policy, algorithm, evaluations): small fixed-seed searches of each paper file
SEARCHES = [("distance-variation", 2, "ho", "cma-me", 30), ("distance-variation", 3, "ho", "map-elites", 25),
            ("distance-rationality", 2, "ho", "map-elites", 25), ("obstacle", 1, "blend-timid", "map-elites", 25)]


@pytest.mark.slow
@pytest.mark.parametrize(("space", "goals", "policy", "algorithm", "n"), SEARCHES)
def test_search_from_the_file_is_bit_identical(tmp_path, space, goals, policy, algorithm, n) -> None:
    named = RunConfig(algorithm=algorithm, space=space, goals=goals, policy=policy, evaluations=n, seed=7)
    named = named.with_overrides({"map_elites.n_init": 10, "emitters.batch_size": 5, "emitters.n_emitters": 2})
    study_file = EXAMPLES / STUDY_ALIASES[(space, goals)]
    if policy != alias_study(space, goals).policy:
        pytest.fail(f"{study_file} runs {alias_study(space, goals).policy}, the check {policy}")
    filed = RunConfig(algorithm=algorithm, study=str(study_file), evaluations=n, seed=7).with_overrides(
        {"map_elites.n_init": 10, "emitters.batch_size": 5, "emitters.n_emitters": 2})
    runs = []
    for k, cfg in enumerate((named, filed)):
        ev = InProcessEvaluator(evaluate_scenario, n_procs=0)
        run_search(cfg, ev, tmp_path / f"r{k}", progress=False, plots=False)
        runs.append(tmp_path / f"r{k}")
    a, b = _evaluations(runs[0]), _evaluations(runs[1])
    assert len(a) == n and a == b
    assert (runs[1] / "study.toml").read_bytes() == study_file.read_bytes()
    from sa_qd_master.runs.config import load_config
    from sa_qd_master.runs.summary import write_summary

    summary = write_summary(runs[1], tmp_path / "summary")  # a committed summary keeps the study too
    assert load_config(summary / "config.toml").study_digest == alias_study(space, goals).digest()
    with np.load(runs[0] / "archive.npz") as za, np.load(runs[1] / "archive.npz") as zb:
        for key in ("index", "solution", "objective", "measures"):
            assert np.array_equal(za[key], zb[key])


def test_run_config_takes_the_study(tmp_path) -> None:
    path = EXAMPLES / "obstacle.toml"
    cfg = RunConfig(study=str(path))
    assert (cfg.space, cfg.goals, cfg.policy, cfg.advance_rule) == ("obstacle", 1, "blend-timid", "reference-near")
    assert cfg.study_digest == alias_study("obstacle", 1).digest()
    with pytest.raises(ConfigError, match=r"^policy: .blend-aggressive. given beside the study"):
        RunConfig(study=str(path), policy="blend-aggressive")
    with pytest.raises(ConfigError, match=r"^measures: given beside the study"):
        RunConfig.from_dict({"study": str(path), "measures": {"collision": {"bins": 3}}})
    bad = tmp_path / "bad.toml"
    bad.write_text((path.read_text()).replace('name = "collision"', 'name = "nope"'))
    with pytest.raises(ConfigError, match=r"measures\[2\]\.name: expected one of"):
        RunConfig(study=str(bad))
    unsupported = tmp_path / "panda.toml"
    text = path.read_text().replace('policy = "blend-timid"', 'policy = "blend-timid"\n[robot]\nname = "panda"', 1)
    unsupported.write_text(text)
    with pytest.raises(ConfigError, match=r"robot 'panda' from a study is not wired"):
        RunConfig(study=str(unsupported))


def test_a_general_study_makes_a_general_space() -> None:
    study = parse_study("""
name = "one-side"
[[goals]]
x = [0.0, 0.1]
y = 0.15
[[goals]]
x = 0.2
y = [0.05, 0.2]
[user]
disturbances = 0.0
[[measures]]
name = "goal_distance"
""")
    space = space_from_study(study)
    assert isinstance(space.encoding, StudyEncoding)
    assert space.encoding.names == ("g1x", "g2y")
    sc = space.to_scenario(np.array([0.05, 0.1]))
    assert sc.goals == ((0.05, 0.15), (0.2, 0.1)) and sc.disturbances == (0.0,) * 5

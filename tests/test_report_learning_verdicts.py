"""`harness report --learning-verdicts`: a baseline not shown to learn carries a dagger wherever
the report names it, each table that names it says what the dagger means, and the index page
says why; a bad file is one line, exit 2."""

from __future__ import annotations

import pytest
import yaml

from harness.cli import main
from harness.errors import UserError
from harness.report.build import ReportOptions, build_report
from harness.report.learning_verdicts import load_learning_verdicts
from tests.test_report_helpers import write_run

VERDICTS = [
    {"method": "her", "shown_to_learn": False, "why": "its critic reads every state as the goal", "see": "reports/credibility/README.md"},
    {"method": "sac", "shown_to_learn": True, "why": "learns lift as the reference does", "see": "reports/credibility/README.md"},
]


def _file(tmp_path, entries, name="verdicts.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(entries))
    return path


@pytest.fixture(scope="module")
def records(tmp_path_factory):
    results = tmp_path_factory.mktemp("records")
    for method in ("dt", "her", "sac"):
        for seed in (0, 1):
            write_run(results, method, "nut_assembly", seed, (0.0, 0.1, 0.2 if method == "dt" else 0.0))
    return results


def test_a_method_not_shown_to_learn_is_marked_in_every_table_and_the_index_says_why(records, tmp_path):
    report = build_report(ReportOptions(results=records, out=tmp_path / "out", reps=200, learning_verdicts=_file(tmp_path, VERDICTS)))
    index = report.files["index.md"].decode()
    assert "- **HER†: not shown to learn** in this harness: its critic reads every state as the goal (reports/credibility/README.md)" in index
    assert "SAC†" not in index and "DT†" not in index and "learns lift as the reference does" not in index  # sac is shown to learn
    tables = {name: data.decode() for name, data in report.files.items() if name.startswith("tables/") and name.endswith(".md")}
    naming = [name for name, text in tables.items() if "HER" in text]
    assert "tables/table1_robosuite.md" in naming and len(naming) >= 3
    for name in naming:
        text = tables[name]
        assert "HER†" in text and "| HER |" not in text, name
        assert "†: not shown to learn in this harness (its credibility run, reports/credibility/README.md); the index page says why." in text, name
    tex = report.files["tables/table1_robosuite.tex"].decode()
    assert r"HER$^\dagger$" in tex


def test_without_a_verdict_against_it_a_method_is_labelled_as_before(records, tmp_path):
    shown = [dict(v, shown_to_learn=True) for v in VERDICTS]
    report = build_report(ReportOptions(results=records, out=tmp_path / "out", reps=200, learning_verdicts=_file(tmp_path, shown)))
    assert not any("†" in data.decode(errors="ignore") for name, data in report.files.items() if name.endswith((".md", ".csv")))
    assert "| HER |" in report.files["tables/table1_robosuite.md"].decode()


def test_a_verdict_with_when_speaks_only_for_the_rows_whose_runs_meet_it(tmp_path):
    """maple not shown to learn, but shown with the semi-MDP reward at >= 0.3 updates a step: the
    default row (reward `last`) and a variant under the bound keep the dagger, the variant that
    meets both values loses it, and the index names the verdict of the marked rows only."""
    results = tmp_path / "records"
    runs = {  # variant overrides -> the resolved config its runs record
        (): {"primitive_reward": "last", "updates_per_env_step": 1.0},
        (("primitive_reward", "smdp"),): {"primitive_reward": "smdp", "updates_per_env_step": 0.03},
        (("primitive_reward", "smdp"), ("updates_per_env_step", 0.3)): {"primitive_reward": "smdp", "updates_per_env_step": 0.3},
    }
    for overrides, config in runs.items():
        for seed in (0, 1):
            write_run(results, "maple", "lift", seed, (0.0, 0.1, 0.2), overrides=dict(overrides), config=config)
    verdicts = [
        {"method": "maple", "shown_to_learn": False, "why": "its choice collapses", "see": "reports/credibility/README.md"},
        {"method": "maple", "shown_to_learn": True, "when": {"primitive_reward": "smdp", "updates_per_env_step": ">= 0.3"}, "why": "it lifts", "see": "reports/credibility/README.md"},
    ]
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=200, variants=True, learning_verdicts=_file(tmp_path, verdicts)))
    table = report.files["tables/other_tasks.md"].decode()
    assert "| MAPLE† |" in table
    assert "| MAPLE† (primitive_reward=smdp) |" in table
    assert "| MAPLE (primitive_reward=smdp,updates_per_env_step=0.3) |" in table
    index = report.files["index.md"].decode()
    assert "- **MAPLE†: not shown to learn** in this harness: its choice collapses (reports/credibility/README.md)" in index
    assert "it lifts" not in index


def test_a_not_shown_verdict_with_when_names_its_configuration_on_the_index(tmp_path):
    results = tmp_path / "records"
    for seed in (0, 1):
        write_run(results, "maple", "lift", seed, (0.0, 0.0, 0.0), config={"primitive_reward": "last"})
    verdicts = [{"method": "maple", "shown_to_learn": False, "when": {"primitive_reward": "last"}, "why": "atomic only", "see": "x.md"}]
    report = build_report(ReportOptions(results=results, out=tmp_path / "out", reps=200, learning_verdicts=_file(tmp_path, verdicts)))
    assert "- **MAPLE† (primitive_reward=last): not shown to learn** in this harness: atomic only (x.md)" in report.files["index.md"].decode()
    assert "| MAPLE† |" in report.files["tables/other_tasks.md"].decode()


@pytest.mark.parametrize(
    ("entries", "message"),
    [
        ({"method": "her"}, "give a list of entries (method, shown_to_learn, why, see)"),
        ([{"method": "her", "shown_to_learn": False}], "entry 0 has ['method', 'shown_to_learn']; give exactly ['method', 'see', 'shown_to_learn', 'why']"),
        ([dict(VERDICTS[0], shown_to_learn="no")], "entry 0 (her): shown_to_learn is 'no'; give true or false"),
        ([VERDICTS[0], VERDICTS[0]], "a method is listed twice with the same when (her)"),
        ([dict(VERDICTS[0], when="smdp")], "entry 0 (her): when is 'smdp'; give a mapping of config keys to values"),
        ([dict(VERDICTS[0], when={"updates_per_env_step": ">= lots"})], "entry 0 (her): when.updates_per_env_step is '>= lots'; a bound is '>= <number>' or '<= <number>'"),
    ],
)
def test_a_bad_verdicts_file_is_one_line(entries, message, tmp_path):
    with pytest.raises(UserError, match=message.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        load_learning_verdicts(_file(tmp_path, entries))


def test_a_missing_verdicts_file_exits_2_naming_it(records, tmp_path, capsys):
    with pytest.raises(SystemExit) as exited:
        main(["report", "--results", str(records), "--out", str(tmp_path / "out"), "--learning-verdicts", str(tmp_path / "nope.yaml")])
    assert exited.value.code == 2
    err = capsys.readouterr().err
    assert f"--learning-verdicts: {tmp_path / 'nope.yaml'} not found" in " ".join(err.split())
    assert not (tmp_path / "out").exists()

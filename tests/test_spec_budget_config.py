import pytest

from harness.errors import UserError
from harness.method_config import parse_overrides, resolve_config
from harness.protocol.budget import get_budget, load_budgets
from harness.protocol.spec import RunSpec, parse_seeds


def test_run_id_is_stable_and_readable():
    spec = RunSpec("bc", "lift", 3, "smoke")
    assert spec.run_id == "smoke/lift/bc/default/seed3"
    with_set = RunSpec("bc", "lift", 3, "smoke", (("lr", 0.01),))
    # a fixed hash: the id must not change between processes or releases
    assert with_set.run_id == RunSpec.from_dict(with_set.to_dict()).run_id
    assert with_set.variant.startswith("set-") and with_set.variant != "default"
    assert with_set.run_id == "smoke/lift/bc/set-" + with_set.variant[4:] + "/seed3"
    assert RunSpec("bc", "lift", 3, "smoke", (("lr", 0.02),)).variant != with_set.variant


def test_parse_seeds():
    assert parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert parse_seeds("3") == [3]
    assert parse_seeds("0,2,5") == [0, 2, 5]
    with pytest.raises(UserError, match="3-1"):
        parse_seeds("3-1")
    with pytest.raises(UserError, match="valid forms"):
        parse_seeds("a-b")


def test_budgets_load_and_are_consistent():
    budgets = load_budgets()
    assert {"smoke", "quick", "paper"} <= set(budgets)
    smoke = get_budget("smoke")
    assert smoke.eval_points() == [0, 40, 80]
    assert smoke.eval_seeds() == [100000, 100001]
    assert smoke.horizon_for("lift", 150) == 40
    assert get_budget("quick").horizon_for("lift", 150) == 150
    with pytest.raises(UserError, match="unknown budget 'huge'"):
        get_budget("huge")
    unpowered = {name: b for name, b in budgets.items() if name != "medium"}
    assert all(b.final_eval_episodes is None and b.final_episodes == b.eval_episodes for b in unpowered.values())  # as before the field
    assert budgets["medium"].final_episodes == 100 and budgets["medium"].eval_episodes == 20  # reference v2's powered final evaluation
    assert budgets["medium"].eval_seeds(final=True)[:20] == budgets["medium"].eval_seeds()
    powered = smoke.with_fields(final_eval_episodes=5)
    assert powered.eval_seeds() == [100000, 100001] and powered.eval_seeds(final=True) == [100000 + i for i in range(5)]
    for bad in (0, 2.5, True, "100"):
        with pytest.raises(UserError, match="final_eval_episodes .* is not an int >= 1"):
            smoke.with_fields(final_eval_episodes=bad)


def test_overrides_are_type_checked():
    assert parse_overrides("bc", ["lr=0.01", "hidden=64"]) == (("hidden", 64), ("lr", 0.01))
    assert parse_overrides("bc", ["lr=1"]) == (("lr", 1.0),)
    with pytest.raises(UserError, match="unknown key for method 'bc'.*valid: batch_size"):
        parse_overrides("bc", ["nope=1"])
    with pytest.raises(UserError, match="expected int"):
        parse_overrides("bc", ["hidden=abc"])
    with pytest.raises(UserError, match="expected key=value"):
        parse_overrides("bc", ["hidden"])


def test_config_layers_defaults_task_budget_set():
    cfg = resolve_config("bc", "lift", "smoke", (("lr", 0.5),))
    assert cfg["hidden"] == 32  # from budgets.smoke
    assert cfg["lr"] == 0.5  # from --set
    assert resolve_config("bc", "lift", "quick", ())["hidden"] == 256


def test_a_profile_can_use_another_profiles_method_settings():
    """medium_long runs the methods' medium settings (method_configs: medium); a profile naming a
    profile that does not exist is a one-line error."""
    assert get_budget("medium_long").config_section == "medium" and get_budget("medium").config_section == "medium"
    for method in ("dt", "e2dt", "her"):
        assert resolve_config(method, "nut_assembly", "medium_long", ()) == resolve_config(method, "nut_assembly", "medium", ())
    assert resolve_config("dt", "nut_assembly", "medium_long", ()) != resolve_config("dt", "nut_assembly", "paper", ())
    text = "a: {dataset_episodes: 1, dataset_mix: {expert: 1.0}, dataset_seed: 0, offline_steps: 0, online_steps: 1, eval_every: 1, eval_episodes: 1, method_configs: b}"
    with pytest.raises(UserError, match=r"budget 'a': method_configs 'b' is not a profile \(valid: a\)"):
        load_budgets(text)


def test_the_credibility_profile_runs_from_scratch_with_the_reference_sac_settings():
    """issue 32: one random log episode, no offline updates, 100,000 online env steps; sac and her
    take the robosuite benchmark's SAC schedule (random warm-up, 0.4 updates per env step); synther
    and maple their own credibility settings (reports/credibility/PLAN.md, 3)."""
    budget = get_budget("credibility")
    assert (budget.dataset_episodes, dict(budget.dataset_mix), budget.offline_steps, budget.online_steps) == (1, {"random": 1.0}, 0, 100_000)
    assert budget.eval_points() == list(range(0, 100_001, 10_000))
    for method in ("sac", "her"):
        cfg = resolve_config(method, "lift", "credibility", ())
        assert cfg["net_arch"] == [256, 256] and cfg["batch_size"] == 128 and cfg["learning_starts"] == 3300
        assert cfg["gradient_steps"] / cfg["train_freq"] == pytest.approx(0.4)
    assert resolve_config("sac", "lift", "medium", ())["learning_starts"] == 0
    synther = resolve_config("synther", "lift", "credibility", ())  # sac's schedule at 5x its update ratio, medium's diffusion
    assert synther["learning_starts"] == 3300 and synther["gradient_steps"] / synther["train_freq"] == pytest.approx(2.0)
    assert (synther["diffusion_width"], synther["synthetic_size"], synther["retrain_every"]) == (256, 50_000, 10_000)
    maple = resolve_config("maple", "lift", "credibility", ())  # from scratch with MAPLE's own warm-up, 10x its update ratio
    assert (maple["offline_logs"], maple["random_primitives"], maple["updates_per_env_step"], maple["primitive_reward"]) == ("none", 3000, 0.3, "smdp")


def test_her_is_sac_plus_the_relabelling_and_its_discount_at_every_budget():
    """her.yaml extends sac.yaml: one place for the shared network, optimiser and budget sizes."""
    her_only = {"n_sampled_goal": 4, "goal_selection_strategy": "future"}
    for budget in load_budgets():
        sac, her = resolve_config("sac", "lift", budget, ()), resolve_config("her", "lift", budget, ())
        assert her == sac | {"gamma": 0.98} | her_only, budget
        assert sac["gamma"] == 0.99

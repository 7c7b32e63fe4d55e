"""tools/reselect.py's replay of the trainer's selection (train/selection.cpp) on hand-made scores."""
import importlib.util
import os

spec = importlib.util.spec_from_file_location(
    "reselect", os.path.join(os.path.dirname(__file__), "..", "..", "tools", "reselect.py"))
reselect = importlib.util.module_from_spec(spec)
spec.loader.exec_module(reselect)


def s(goals, fuel, delay=0.0):
    return {"mean_goals": goals, "mean_fuel_kg": fuel, "mean_delay_s": delay}


# iteration 20: most goals, most fuel; 40: 0.1 goals fewer, 10 kg less; 60: a lucky screening (34.15
# goals) that its confirmation (33.9) brings to 33.95 over 256 + 1024 episodes
SCORES = [(20, s(34.2, 2885), s(34.2, 2885)), (40, s(34.1, 2875), s(34.1, 2875)), (60, s(34.15, 2875), s(33.9, 2875))]


def test_a_tiebreak_weight_picks_the_most_goals():
    assert reselect.replay(SCORES, 0, "fuel", 256, 1024) == 20


def test_a_fuel_weight_trades_goals_for_fuel_and_the_confirmation_rejects_a_lucky_screening():
    # 0.02 per kg: 10 kg are worth 0.2 goals > 0.1; iteration 60 passes screening (-23.35 >= -23.40)
    # but its confirmed score (33.95 - 57.5 = -23.55) loses
    assert reselect.replay(SCORES, 0.02, "fuel", 256, 1024) == 40
    # without a confirmation the lucky screening wins
    assert reselect.replay(SCORES, 0.02, "fuel", 256, 0) == 60


def test_equal_scores_go_to_the_later_policy_and_delay_counts_only_when_late():
    same = [(20, s(30, 0, 5), s(30, 0, 5)), (40, s(30, 0, 5), s(30, 0, 5))]
    assert reselect.replay(same, 0, "delay", 4, 4) == 40
    early = [(20, s(30, 0, -50), s(30, 0, -50)), (40, s(30, 0, 1), s(30, 0, 1))]
    assert reselect.replay(early, 1.0, "delay", 4, 4) == 20

"""The paper's grid names its own scenarios and approaches: a scenario or an approach added
to the registries (a plug-in, the walled scenes) changes neither the grid nor the claims."""

import pytest
from numba import njit

from sinrl.eval import claims
from sinrl.eval.paper import PAPER_APPROACHES, PAPER_SCENARIOS
from sinrl.pipelines.reproduce import BUDGETS, Budget, Plan, grid
from sinrl.policies import GoalSeekingPolicy
from sinrl.sim import SCENARIOS, Scenario, register_scenario
from sinrl.sim.scenarios import unregister
from sinrl.train.approaches import Approach, register
from sinrl.train.approaches import unregister as unregister_approach


@njit
def draw_lane(i, n, u, c, circle_r, square):
    half = 0.5 * square
    return -half, 6.0 * u[c] - 3.0, half, 6.0 * u[c + 1] - 3.0, True


@pytest.fixture
def extra_entries():
    register_scenario(Scenario("test_extra_lane", "a lane", 4, draw_lane, True, lambda c: c))
    register(Approach("test-extra-robot", "x", "observation", lambda spec: GoalSeekingPolicy()))
    try:
        yield
    finally:
        unregister("test_extra_lane")
        unregister_approach("test-extra-robot")


def _cells(jobs):
    return sorted((j.algo, j.scenario, j.seed, j.steps) for j in jobs)


def test_the_grid_is_the_paper_s_whatever_is_registered(tmp_path, extra_entries):
    assert "test_extra_lane" in SCENARIOS
    for budget, plan in BUDGETS.items():
        jobs = grid(budget, tmp_path)
        assert {j.scenario for j in jobs} == set(PAPER_SCENARIOS)
        assert {j.algo for j in jobs} == set(PAPER_APPROACHES)
        assert len(jobs) == sum(p.seeds * len(PAPER_SCENARIOS) for p in plan.plans.values())
    full = _cells(grid("full", tmp_path))
    assert ("sarl", "random", 4, 1_000_000) in full and ("si-ppo", "random", 9, 10**7) in full


def test_the_claims_look_only_at_the_paper_s_scenarios(extra_entries):
    assert claims.unseen("circle_crossing") == ("circle_interaction", "random")
    assert "test_extra_lane" not in claims.UNSEEN


def test_a_budget_without_a_plan_for_one_of_the_paper_s_approaches_is_refused():
    with pytest.raises(ValueError, match="missing: sarl"):
        Budget({a: Plan({}, 1) for a in PAPER_APPROACHES if a != "sarl"}, episodes=1)

"""Limits in the library: hopeless exact searches are refused from Python as from the CLI, tree
sizes are exact integers printed without float conversion, errors say what the user typed."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.cli import main
from roadmap_stealth.errors import SolverError
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import bruteforce_nodes, check_tree, format_count, solve
from roadmap_stealth.search.limits import tree_size

GRID = str(bundled_map("grid_10x10.txt"))


@pytest.fixture(scope="module")
def grid():
    plan = load_plan(GRID)
    return plan, build_roadmap(plan, "grid")


def _game(grid, horizon, **kwargs):
    plan, graph = grid
    return build_game(plan, graph, agent=(0.5, 0.5), guard=(9.5, 9.5), horizon=horizon,
                      penalty=1.0, options=GameOptions(**kwargs))


@given(st.integers(min_value=0, max_value=10**400))
@settings(max_examples=300, deadline=None)
def test_format_count_has_three_significant_digits_of_any_integer(n):
    text = format_count(n)
    if n < 10**6:
        assert text == str(n)
        return
    mantissa, exponent = text.split("e+")
    value_digits = int(mantissa.replace(".", ""))  # three digits
    assert 100 <= value_digits <= 999
    # |shown - n| <= half a unit in the third digit (exact integer arithmetic, no float)
    shown_times_100 = value_digits * 10 ** int(exponent)
    assert abs(shown_times_100 - 100 * n) <= 10 ** int(exponent) // 2 + 1


def test_format_count_agrees_with_float_formatting_where_floats_work():
    for n in (10**6, 123456789, 999_500_000, 10**16 + 1, 7 * 10**300):
        assert float(format_count(n)) == pytest.approx(float(f"{n:.3g}"), rel=1e-2)


@pytest.mark.parametrize("horizon", [1, 2, 5, 9])
@pytest.mark.parametrize("allow_stay", [True, False])
def test_tree_size_is_the_brute_force_count(grid, horizon, allow_stay):
    game = _game(grid, horizon, allow_stay=allow_stay)
    assert tree_size(game) == (bruteforce_nodes(game), True)


def test_tree_size_stops_counting_past_the_cap(grid):
    game = _game(grid, 60)
    nodes, exact = tree_size(game, cap=10**20)
    assert not exact and 10**20 < nodes < bruteforce_nodes(game)


def test_solve_from_python_refuses_a_hopeless_brute_force_with_the_estimate(grid):
    game = _game(grid, 12)
    with pytest.raises(SolverError) as info:
        solve(game, "bruteforce")
    assert "estimate" in info.value.message and info.value.source == "method"
    assert format_count(bruteforce_nodes(game)) in info.value.message
    with pytest.raises(SolverError, match="square root"):
        solve(_game(grid, 40), "alphabeta")
    # a budget makes it legal again, and the answer says it is not optimal
    result = solve(game, "bruteforce", max_nodes=500)
    assert not result.optimal and result.nodes <= 500


def test_a_large_tree_gets_a_note_in_the_result(grid, monkeypatch):
    monkeypatch.setattr("roadmap_stealth.search.limits.LARGE_TREE", 10)
    game = _game(grid, 2)
    assert check_tree(game, "minimax").startswith("estimate up front")
    assert check_tree(game, "minimax", max_seconds=1.0) is None
    assert check_tree(game, "minimax", max_nodes=10**6) is None
    assert check_tree(game, "minimax", max_nodes=10**20) is not None  # no bound in practice
    assert "notes" in solve(game).stats


def test_a_thousand_step_horizon_prints_its_tree_size_without_overflow(capsys):
    code = main(["solve", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "1000",
                 "-P", "3", "--method", "bruteforce"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and "create more than 1.31e+41 nodes," in err[-1] and "--max-nodes" in err[-1]
    assert err[-1].startswith("roadmap-stealth: error: --method: estimate")


@pytest.mark.parametrize("spelling", ["-T", "-H", "--horizon"])
def test_solve_and_simulate_parse_the_horizon_alike_and_name_it_as_typed(capsys, spelling):
    for command in (["solve", GRID], ["simulate", GRID, "--steps", "1"]):
        code = main([*command, "--agent", "0.5,0.5", "--guard", "9.5,9.5", spelling, "0",
                     "-P", "1"])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and "horizon T must be at least 1" in err[-1], err


@pytest.mark.parametrize("command", ["solve", "simulate"])
def test_budget_errors_name_the_option_as_typed(capsys, command):
    extra = ["--steps", "1"] if command == "simulate" else []
    base = [command, GRID, *extra, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "-T", "2",
            "-P", "1"]
    for flag, value in (("--max-nodes", "-1"), ("--max-seconds", "nan"),
                        ("--max-seconds", "-2")):
        assert main([*base, flag, value]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err[-1].startswith(f"roadmap-stealth: error: {flag}: must be"), err
    # 0 is a legal budget in both: stop at once with the fallback answer
    assert main([*base, "--max-nodes", "0", "--json"]) == 0
    capsys.readouterr()


def test_graph_spur_length_is_the_new_name_and_prune_still_works_with_a_note(tmp_path, capsys):
    plan = str(bundled_map("office.geojson"))
    assert main(["graph", plan, "--method", "medial-axis", "--spur-length", "1.0"]) == 0
    assert "deprecated" not in capsys.readouterr().err
    assert main(["graph", plan, "--method", "medial-axis", "--prune", "1.0"]) == 0
    assert "now --spur-length" in capsys.readouterr().err
    assert main(["graph", plan, "--method", "medial-axis", "--spur-length", "-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("roadmap-stealth: error: --spur-length"), err


def test_mcts_work_beyond_reach_is_refused_unless_a_time_budget_bounds_it(grid):
    game = _game(grid, 3)
    with pytest.raises(SolverError, match="iterations") as info:
        solve(game, "mcts", iterations=10**20)
    assert info.value.source == "iterations" and "max_seconds" in info.value.message
    # (no exact slice: the iterations themselves are what the budget must bound)
    assert solve(game, "mcts", iterations=10**20, max_seconds=0.2,
                 exact_share=0.0).stats["iterations"] > 0
    assert check_tree(game, "mcts", iterations=10**9).startswith("estimate up front")
    assert check_tree(game, "mcts", iterations=100) is None


def test_a_node_budget_beyond_the_limit_does_not_unlock_a_hopeless_brute_force(grid):
    with pytest.raises(SolverError, match="at most"):
        solve(_game(grid, 12), "bruteforce", max_nodes=10**20)


def test_an_unwritable_output_folder_is_reported_by_the_path_the_user_typed(tmp_path, capsys,
                                                                            monkeypatch):
    import tempfile

    def refuse(*args, dir=None, **kwargs):
        raise PermissionError(13, "Permission denied", f"{dir}/.pic.abc123.png")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    target = str(tmp_path / "pic.png")
    assert main(["plot", GRID, "-o", target]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == f"roadmap-stealth: error: {target}: Permission denied"


def test_missions_longer_than_the_limit_are_refused_before_any_work(capsys):
    code = main(["simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "--steps",
                 str(10**20), "-H", "2", "-P", "1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err == [
        "roadmap-stealth: error: --steps: a mission of 1.00e+20 steps is above the limit of "
        "100,000 (each step replans)"]


def test_the_minimax_guard_of_a_long_mission_is_refused_with_the_option_to_give(capsys):
    base = ["simulate", GRID, "--agent", "0.5,0.5", "--guard", "9.5,9.5", "--steps", "1",
            "-H", "500", "-P", "3", "--iterations", "5"]
    assert main(base) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("roadmap-stealth: error: --guard-policy: the minimax guard's replies: "
                          "estimate") and "--max-seconds" in err
    # with a time budget the same mission answers (the guard's replies share the budget; the
    # budget holds the game's build too, so it leaves room for a loaded machine's build)
    assert main([*base, "--max-seconds", "3", "--json"]) == 0
    capsys.readouterr()

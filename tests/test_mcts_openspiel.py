"""The OpenSpiel adapter plays exactly our game, against one guard or a team (skipped when
OpenSpiel is not installed).

The MCTSBot run is in a subprocess so that OpenSpiel's interpreter shutdown cannot affect the
test run; the state-string walk is small and runs in-process."""

import subprocess
import sys
import textwrap

import pytest

from roadmap_stealth.game.instances import random_graph_game, random_team_game
from roadmap_stealth.testing import joint_minimax_value

pytest.importorskip("pyspiel")

SCRIPT = textwrap.dedent("""
    import numpy as np
    from open_spiel.python.algorithms import mcts
    from roadmap_stealth.game.instances import random_graph_game, random_team_game
    from roadmap_stealth.openspiel_adapter import as_openspiel

    for seed in range(15):
        game = random_graph_game(seed, n=6, horizon=3)
        os_game = as_openspiel(game)
        assert as_openspiel(game) is os_game
        rng = np.random.default_rng(seed)
        state = os_game.new_initial_state()
        agent, guard = [game.agent_start], [game.guard_start]
        while not state.is_terminal():
            player = state.current_player()
            legal = state.legal_actions()
            move = int(rng.choice(legal))
            (agent if player == 0 else guard).append(move)
            clone = state.clone()
            state.apply_action(move)
            assert clone.current_player() == player  # the clone is independent
        value, _ = game.play_value(agent, guard)
        assert state.returns() == [value, -value], (state.returns(), value)
        evaluator = mcts.RandomRolloutEvaluator(1, np.random.RandomState(seed))
        bot = mcts.MCTSBot(os_game, 2.0, 100, evaluator, random_state=np.random.RandomState(seed))
        first = bot.step(os_game.new_initial_state())
        assert first in game.moves[game.agent_start]
    team = random_team_game(1, guards=3, n=6, horizon=2)
    os_team = as_openspiel(team)
    evaluator = mcts.RandomRolloutEvaluator(1, np.random.RandomState(0))
    bot = mcts.MCTSBot(os_team, 2.0, 100, evaluator, random_state=np.random.RandomState(0))
    assert bot.step(os_team.new_initial_state()) in team.moves[team.agent_start]
    print("ok")
""")


def test_adapter_plays_our_game_and_mctsbot_runs_on_it():
    run = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip().endswith("ok")


def test_openspiel_state_strings_tell_seen_sets_apart():
    from roadmap_stealth.openspiel_adapter import as_openspiel

    game = random_graph_game(3, horizon=3)
    spiel = as_openspiel(game)
    by_string: dict[str, float] = {}

    def walk(state):
        if state.is_terminal():
            key = str(state)
            value = state.returns()[0]
            assert by_string.setdefault(key, value) == pytest.approx(value)
            return
        for action in state.legal_actions():
            walk(state.child(action))

    walk(spiel.new_initial_state())
    assert by_string


@pytest.mark.parametrize("guards", [2, 3])
@pytest.mark.parametrize("seed", range(5))
def test_openspiel_alpha_beta_on_a_team_game_gives_the_joint_move_value(guards, seed):
    """Player 1 moves once per guard in a row; OpenSpiel's own alpha-beta and minimax then
    solve the team game to the value of the brute force over joint guard moves."""
    from open_spiel.python.algorithms import minimax

    from roadmap_stealth.openspiel_adapter import as_openspiel

    game = random_team_game(seed, guards=guards, n=6, horizon=2, kinds=1 + seed % 3)
    spiel = as_openspiel(game)
    exact = joint_minimax_value(game)
    depth = spiel.max_game_length()
    assert depth == (1 + guards) * game.horizon
    value, first = minimax.alpha_beta_search(spiel, maximum_depth=depth, maximizing_player_id=0)
    assert value == pytest.approx(exact)
    state = spiel.new_initial_state()
    assert minimax.expectiminimax(state, depth, None, 0)[0] == pytest.approx(exact)
    assert first in game.moves[game.agent_start]


@pytest.mark.parametrize("seed", range(5))
def test_a_team_play_through_openspiel_returns_its_value(seed):
    """Random plays: player 1 moves k times per step, in team order, and the returns are the
    team game's value of the play."""
    import numpy as np

    from roadmap_stealth.openspiel_adapter import as_openspiel

    game = random_team_game(seed, guards=3, n=6, horizon=3)
    spiel = as_openspiel(game)
    rng = np.random.default_rng(seed)
    state = spiel.new_initial_state()
    agent, guards = [game.agent_start], [[g] for g in game.guard_starts]
    players = []
    while not state.is_terminal():
        player = state.current_player()
        move = int(rng.choice(state.legal_actions()))
        players.append(player)
        if player == 0:
            agent.append(move)
        else:
            i = (len(players) - 1) % 4 - 1
            assert state.action_to_string(player, move) == f"guard {i + 1}->{move}"
            guards[i].append(move)
        state.apply_action(move)
    assert players == [0, 1, 1, 1] * game.horizon
    value, _ = game.play_value(agent, guards)
    assert state.returns() == pytest.approx([value, -value])

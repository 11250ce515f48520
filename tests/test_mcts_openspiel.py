"""The OpenSpiel adapter plays exactly our game (skipped when OpenSpiel is not installed).

The MCTSBot run is in a subprocess so that OpenSpiel's interpreter shutdown cannot affect the
test run; the state-string walk is small and runs in-process."""

import subprocess
import sys
import textwrap

import pytest

from roadmap_stealth.game.instances import random_graph_game

pytest.importorskip("pyspiel")

SCRIPT = textwrap.dedent("""
    import numpy as np
    from open_spiel.python.algorithms import mcts
    from roadmap_stealth.game.instances import random_graph_game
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

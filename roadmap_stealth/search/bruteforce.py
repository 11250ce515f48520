"""The full minimax tree: the reference every other solver is tested against.

Deliberately plain: it walks the game only through the public state interface (initial_state,
legal_moves, apply, returns), so it shares no code with the fast solvers. Every child of every
node is created (nodes = the whole tree minus the root; see counting.py for the closed form).
"""

from __future__ import annotations

from .base import Solver
from .termination import BudgetExhausted, Termination


class BruteForceSolver(Solver):
    name = "bruteforce"
    supports_teams = True  # it plays the guards' sub-moves through the play interface

    def _search(self, termination: Termination):
        game = self.game
        check = termination.next_check(0)
        policy: dict[int, int] = {}

        replies: dict = {}  # the guards' step-1 reply -> the agent's best answer to it

        def visit(state):
            nonlocal check
            if game.is_terminal(state):
                return game.returns(state), ()
            maximise = game.current_player(state) == 0
            best, best_pv = None, ()
            for move in game.legal_moves(state):
                self.nodes += 1
                if self.nodes >= check:
                    if termination.should_stop(self.nodes):
                        raise BudgetExhausted
                    check = termination.next_check(self.nodes)
                value, pv = visit(game.apply(state, move))
                if best is None or (value > best if maximise else value < best):
                    best, best_pv = value, (move, *pv)
            if maximise and state.t == 1:
                replies[state.guard] = best_pv[0]
            return best, best_pv

        root = game.initial_state()
        best, best_pv = None, ()
        for move in game.legal_moves(root):
            self.nodes += 1
            if self.nodes >= check and termination.should_stop(self.nodes):
                raise BudgetExhausted
            replies.clear()
            value, pv = visit(game.apply(root, move))
            if best is None or value > best:
                best, best_pv = value, (move, *pv)
                policy = dict(replies)
                self.offer(value, best_pv)
        return best, best_pv, policy

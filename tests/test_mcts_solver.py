"""MCTS-Solver carried through (docs/mcts.md "MCTS-Solver"): a proven node draws no more visits,
selection only goes to children that can still change their parent's answer, and the reported
interval, value and move agree with an independent exact reference (memoised minimax) on small
random grids."""

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import GameError
from roadmap_stealth.game import AGENT, State
from roadmap_stealth.game.instances import grid_game, random_graph_game
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.search import solve
from roadmap_stealth.search.mcts import MCTSSolver, open_loop_floors
from roadmap_stealth.search.mcts_tree import SearchTree, open_loop_value
from roadmap_stealth.testing import exact_values, first_move_values, tree_nodes

TOL = 1e-7


@st.composite
def small_grid_games(draw):
    """A random ASCII grid of 3-5 x 3-5 cells (about a quarter blocked), two distinct free
    cells of one component as starts, T = 2-4, P in [0, 20]."""
    h, w = draw(st.integers(3, 5)), draw(st.integers(3, 5))
    cells = draw(st.lists(st.integers(0, 99), min_size=h * w, max_size=h * w))
    free = [i for i, c in enumerate(cells) if c >= 25]
    assume(len(free) >= 2)
    text = "\n".join("".join("." if cells[r * w + c] >= 25 else "#" for c in range(w))
                     for r in range(h)) + "\n"
    a, g = draw(st.lists(st.sampled_from(free), min_size=2, max_size=2, unique=True))
    horizon, penalty = draw(st.integers(2, 4)), draw(st.floats(0, 20))
    try:
        return grid_game(text, (a % w + 0.5, h - a // w - 0.5),
                         (g % w + 0.5, h - g // w - 0.5), horizon, penalty)
    except GameError:  # the starts lie in different components
        assume(False)


def _index(game, node_id):
    return list(game.node_ids).index(node_id)


@settings(max_examples=40, deadline=None)
@given(small_grid_games(), st.integers(1, 600), st.integers(0, 2**16),
       st.sampled_from(["default", "macro"]))
def test_interval_value_and_move_agree_with_exact_minimax(game, iterations, seed, preset):
    firsts, exact = first_move_values(game)
    result = solve(game, "mcts", seed=seed, iterations=iterations, preset=preset)
    scale = TOL * max(1.0, abs(exact))
    lo, hi = result.value_lower, result.value_upper
    assert lo is not None and hi is not None  # the default rules bound every node
    assert lo - scale <= exact <= hi + scale
    assert lo - scale <= result.value <= hi + scale
    assert result.to_json()["value_lower"] == lo and result.to_json()["value_upper"] == hi
    move_value = firsts[_index(game, result.agent_path[1])]
    if result.optimal:
        assert math.isclose(result.value, exact, abs_tol=scale)
        assert lo == hi == result.value  # the value itself, not two rounded bounds
    if result.stats["move_proven"]:  # a proven move is an optimal one
        assert math.isclose(move_value, exact, abs_tol=scale)
    # a move whose proven lower bound dominates every sibling's upper bound is the one chosen
    kids = {_index(game, k["move"]): k for k in result.stats["root_children"]
            if k["option"] is None}
    for m, k in kids.items():
        if all(k["lower"] >= o["upper"] + scale for n, o in kids.items() if n != m):
            assert _index(game, result.agent_path[1]) == m


class _RecordingTree(SearchTree):
    """A search tree that keeps the path of the last iteration."""

    def _backprop(self, path, value):
        self.last_path = list(path)
        super()._backprop(path, value)


@settings(max_examples=30, deadline=None)
@given(small_grid_games(), st.integers(1, 400), st.integers(0, 2**16), st.booleans())
def test_proven_nodes_draw_no_visits_and_selection_can_change_the_answer(
        game, iterations, seed, transpositions):
    options = MCTSSolver(game, transpositions=transpositions).options
    tree = _RecordingTree(game, options, seed)
    eps = tree.eps
    proven_counts: dict[int, tuple] = {}
    for _ in range(iterations):
        if tree.settled():
            break
        nodes = tree_nodes(tree.root)
        before = {id(n): (n.lower, n.upper, n.explore_count) for n in nodes}
        root_closed = tree.proven(tree.root)
        tree.last_path = None
        tree.iterate()
        path = tree.last_path or []
        for parent, child in zip(path, path[1:], strict=False):
            if parent is tree.root and root_closed:
                continue  # settling a root closed by its bounds alone (tests/test_mcts_internals)
            if id(child) not in before or not parent.children:
                continue  # created in this iteration
            c_lo, c_hi, _ = before[id(child)]
            assert c_hi - c_lo > eps, "a proven child was selected"
            sibs = [before[id(k)] for k in parent.children if id(k) in before]
            if parent.turn == AGENT:  # the child can still beat the best proven lower bound
                assert c_hi > max(s[0] for s in sibs) + eps
            else:  # edge penalties: compare what the guard's mover sees
                pen = {id(k): k.edge_penalty for k in parent.children}
                best = min(before[id(k)][1] - pen[id(k)] for k in parent.children
                           if id(k) in before)
                assert c_lo - child.edge_penalty < best - eps
        for node in tree_nodes(tree.root):
            if node is tree.root:
                continue
            if id(node) in proven_counts:
                assert node.explore_count == proven_counts[id(node)], "a proven node was visited"
            elif tree.proven(node):
                proven_counts[id(node)] = node.explore_count
    assert tree.iterations >= 1


def test_a_proven_root_child_stops_drawing_visits_on_a_25x15_grid():
    """The bundled 25 x 15 grid at T = 10: every root child proven during the search keeps the
    visit count it had when its proof arrived, to the end of the search (about 14,000
    iterations, when the root is proven)."""
    text = bundled_map("paper_25x15.txt").read_text()
    game = grid_game(text, (12.5, 8.5), (0.5, 0.5), 10, 3.0)
    tree = SearchTree(game, MCTSSolver(game).options, 0)
    at_proof: dict[int, int] = {}
    while tree.iterations < 20_000 and not tree.settled():
        tree.iterate()
        for k in tree.root.children or ():
            if tree.proven(k):
                at_proof.setdefault(id(k), k.explore_count)
                assert k.explore_count == at_proof[id(k)]
    assert at_proof  # some child was proven on the way


@settings(max_examples=25, deadline=None)
@given(small_grid_games(), st.integers(1, 300), st.integers(0, 2**16))
def test_every_node_interval_holds_on_small_grids(game, iterations, seed):
    v = exact_values(game)
    tree = SearchTree(game, MCTSSolver(game).options, seed)
    for _ in range(iterations):
        tree.iterate()
    for node in tree_nodes(tree.root):
        exact = v(State(node.t, node.turn, node.agent, node.guard, node.token, 0))
        scale = TOL * max(1.0, abs(exact))
        assert node.lower - scale <= exact <= node.upper + scale


def _guard_paths(game, g, steps):
    if steps == 0:
        yield [g]
        return
    for h in game.moves[g]:
        for rest in _guard_paths(game, h, steps - 1):
            yield [g, *rest]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 3), st.randoms(use_true_random=False))
def test_a_walks_open_loop_value_is_its_worst_case_over_every_guard_path(seed, horizon, rnd):
    game = random_graph_game(seed, n=6, horizon=horizon, extra_edges=2)
    walk = [game.agent_start]
    for _ in range(horizon):
        walk.append(rnd.choice(list(game.moves[walk[-1]])))
    tree = SearchTree(game, MCTSSolver(game).options, 0)
    worst = min(game.play_value(walk, path)[0]
                for path in _guard_paths(game, game.guard_start, horizon))
    value = open_loop_value(tree, walk, game.guard_start, game.initial_state().token)
    assert math.isclose(value, worst, abs_tol=1e-9)


@settings(max_examples=30, deadline=None)
@given(small_grid_games(), st.integers(1, 300), st.integers(0, 2**16))
def test_open_loop_floors_never_exceed_a_first_moves_exact_value(game, iterations, seed):
    firsts, _ = first_move_values(game)
    tree = SearchTree(game, MCTSSolver(game).options, seed)
    for _ in range(iterations):
        tree.iterate()
    for kid, floor in open_loop_floors(tree).items():
        exact = firsts[kid.agent]
        assert kid.lower <= floor <= exact + TOL * max(1.0, abs(exact))

"""The game protocol names everything the solvers, missions and sweeps use on a game.

An AST scan of ``search/``, ``online.py`` (with ``planners.py`` and ``guards.py``) and
``sweeps.py`` collects every attribute read on a game (``game.x``, ``self.game.x``,
``getattr(game, "x")``, on parameters named or annotated as a game and on games made from one by
``with_starts``, ``restart`` or ``covering``) and checks it against the members of
:class:`~roadmap_stealth.game.protocol.GameProtocol`, so a new undeclared use fails here instead
of breaking the next game that implements the protocol.
"""

from __future__ import annotations

import ast
from pathlib import Path

import roadmap_stealth
from roadmap_stealth.game import GameProtocol, TeamGameProtocol, grid_game
from roadmap_stealth.game.instances import random_team_game

PACKAGE = Path(roadmap_stealth.__file__).parent
#: The solvers, the online missions with their planners and guards, and the sweeps.
SCANNED = sorted((PACKAGE / "search").glob("*.py")) + [
    PACKAGE / name for name in ("online.py", "planners.py", "guards.py", "sweeps.py")]
#: Calls whose result is a game made from another game.
GAME_MAKERS = {"with_starts", "restart", "covering", "sweep_game", "build_game", "_mission_game"}
GAME_TYPES = {"GameProtocol", "TeamGameProtocol", "StealthGame", "TeamGame"}


def _declared(name: str) -> set[str]:
    tree = ast.parse((PACKAGE / "game" / "protocol.py").read_text(encoding="utf-8"))
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name)
    return {n.target.id if isinstance(n, ast.AnnAssign) else n.name for n in cls.body
            if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
            or isinstance(n, ast.FunctionDef)}


def protocol_members() -> set[str]:
    """Attributes and methods the protocol classes declare (read from their source): the
    game's, and the team game's additions."""
    return _declared("GameProtocol") | _declared("TeamGameProtocol")


def _is_game_annotation(annotation: ast.expr | None) -> bool:
    return annotation is not None and any(
        isinstance(n, ast.Name) and n.id in GAME_TYPES
        or isinstance(n, ast.Constant) and isinstance(n.value, str)
        and any(t in n.value for t in GAME_TYPES)
        for n in ast.walk(annotation))


def _maker(call: ast.expr) -> bool:
    if not isinstance(call, ast.Call):
        return False
    func = call.func
    name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
    return name in GAME_MAKERS


def _game_names(func: ast.FunctionDef | ast.AsyncFunctionDef) -> set[str]:
    """Names that hold a game inside ``func``: its game parameters and games made from them."""
    args = [*func.args.posonlyargs, *func.args.args, *func.args.kwonlyargs]
    names = {a.arg for a in args if a.arg == "game" or _is_game_annotation(a.annotation)}
    for node in ast.walk(func):
        if isinstance(node, ast.Assign) and _maker(node.value):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return names


def _is_game(node: ast.expr, names: set[str]) -> bool:
    if isinstance(node, ast.Name):
        return node.id in names
    # self.game, self._game: a solver's game
    return (isinstance(node, ast.Attribute) and node.attr in ("game", "_game")
            and isinstance(node.value, ast.Name) and node.value.id == "self")


def game_uses(source: str) -> set[str]:
    """Every attribute read on a game in ``source``."""
    uses = set()
    for func in ast.walk(ast.parse(source)):
        if not isinstance(func, ast.FunctionDef | ast.AsyncFunctionDef):
            continue
        names = _game_names(func)
        for node in ast.walk(func):
            if isinstance(node, ast.Attribute) and _is_game(node.value, names):
                uses.add(node.attr)
            elif (isinstance(node, ast.Call) and getattr(node.func, "id", None)
                  in ("getattr", "hasattr") and len(node.args) >= 2
                  and _is_game(node.args[0], names) and isinstance(node.args[1], ast.Constant)):
                uses.add(node.args[1].value)
    return uses


def test_the_protocol_names_every_attribute_the_solvers_missions_and_sweeps_use():
    declared = protocol_members()
    undeclared = {}
    for path in SCANNED:
        missing = game_uses(path.read_text(encoding="utf-8")) - declared
        if missing:
            undeclared[path.relative_to(PACKAGE).as_posix()] = sorted(missing)
    assert not undeclared, f"game attributes used but not in GameProtocol: {undeclared}"


def test_the_scan_sees_every_kind_of_use():
    source = '''
def solve(game, other):
    game.alpha
    moved = game.with_starts(agent=1)
    moved.beta
    getattr(game, "gamma", None)
    other.not_a_game


def typed(g: "GameProtocol"):
    g.delta


class Solver:
    def run(self):
        self.game.epsilon
'''
    assert game_uses(source) == {"alpha", "with_starts", "beta", "gamma", "delta", "epsilon"}


def test_the_scan_finds_uses_in_the_scanned_modules():
    uses = set().union(*(game_uses(p.read_text(encoding="utf-8")) for p in SCANNED))
    # the play interface, the raw tables and the read-outs are all seen
    assert {"moves", "detect", "reward", "play_value", "seen_area", "with_starts",
            "shared"} <= uses


def test_the_stealth_game_implements_every_member():
    game = grid_game("....\n....\n", (0.5, 0.5), (3.5, 1.5), 2, 1.0)
    assert isinstance(game, GameProtocol)
    missing = [m for m in sorted(_declared("GameProtocol")) if not hasattr(game, m)]
    assert not missing


def test_the_team_game_implements_every_team_member():
    game = random_team_game(3, guards=2)
    assert isinstance(game, TeamGameProtocol)
    one_guard = {"guard_start", "detect", "detect_matrix"}
    members = (_declared("GameProtocol") - one_guard) | _declared("TeamGameProtocol")
    assert not [m for m in sorted(members) if not hasattr(game, m)]
    assert not [m for m in sorted(one_guard) if hasattr(game, m)]

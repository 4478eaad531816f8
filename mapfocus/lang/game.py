"""Choosing among mates game-theoretically (section 4.3 of the paper).

"Behavior selection explicitly considered other robot possibly choice, using
a game theory based framework." Where several robots could take one role --
answer a help call, go to an item -- each robot forms, from its own focused
map, the game among itself and the mates it sees:

* **players** ``P``: me and the idle mates in my focused map;
* **options** ``O``: the calls (or items) in my focused map; option ``o``
  takes at most ``capacity(o)`` players (1 for a call: one supporter);
* **utilities** ``u(p, o)``: a callable (later compiled from rule-file
  expressions such as ``-distance``); every player may also take the
  implicit option **none**, worth ``threshold`` (0 unless set). A pair
  ``(p, o)`` is *admissible* when ``u(p, o) > threshold``: nobody takes an
  option worth no more than doing nothing.

The robot then plays its own part of the solution (:meth:`Assignment.choice`
of itself) and leaves the others to their own computation.

The solver: greedy on globally ranked pairs
-------------------------------------------
:func:`solve` evaluates ``u`` on every pair of ``P x O``, keeps the
admissible ones, sorts them by the **priority key**
``(-u(p, o), p, o)`` -- utility descending, ties by player id, then option
id -- and scans them once: a pair is taken when its player is still
unassigned and its option still has room. Nothing else is random or
order-dependent, so the result does not depend on the order in which
``players`` and ``options`` are given.

>>> where = {"r1": 0.0, "r2": 1.0, "r3": 5.0}          # robots on a line
>>> items = {"a": 0.5, "b": 4.0}
>>> u = lambda p, o: -abs(where[p] - items[o])          # utility = -distance
>>> a = solve(["r1", "r2", "r3"], ["a", "b"], u, threshold=-10)
>>> a.choice("r1"), a.choice("r2"), a.choice("r3")
('a', None, 'b')
>>> a.evaluations, a.comparisons, a.work                # 6 + (6*3 sort + 3 scanned)
(6, 21, 27)

``r1`` and ``r2`` are both 0.5 m from ``a``: the tie goes to the smaller id,
and ``r2`` gets nothing because ``b`` is closer to ``r3``.

Why the result is an equilibrium (proof)
----------------------------------------
Read the game as a congestion game with priorities: a player who picks
option ``o`` gets ``u(p, o)`` if it is among the ``capacity(o)`` claimants
of ``o`` with the best priority key, and the none-payoff ``threshold``
otherwise (it is displaced and does nothing). Every player ranks options by
the *same* table ``u`` that the options use to rank players. Then:

**Claim.** The greedy assignment ``A`` has no blocking pair: there is no
player ``p`` and option ``o'`` with ``key(p, o') < key(p, A(p))`` (``p``
prefers ``o'``; ``none`` ranks after every admissible pair) such that ``o'``
has spare capacity in ``A`` or holds a player ``q`` with
``key(q, o') > key(p, o')``. Hence ``A`` is a stable matching and a pure
Nash equilibrium of the game above.

*Proof.* Take ``p`` and an admissible ``o'`` that ``p`` prefers to
``A(p)``. If the scan stopped early, before reaching ``(p, o')``, then
every option was full (``p`` was unassigned: its pair ``(p, A(p))``, if
any, ranks after ``(p, o')``), so ``o'`` is full with holders taken at
earlier pairs. Otherwise the scan met ``(p, o')`` before ``(p, A(p))``
(or ``p`` was never assigned), so ``p`` was still unassigned then, and the
pair was refused only because ``o'`` was full. Options never lose players,
so either way ``o'`` is full in ``A``, and each of its holders ``q`` was
taken at a pair ``(q, o')`` scanned earlier, i.e.
``key(q, o') < key(p, o')``. So ``o'`` has neither room nor a holder that
``p`` outranks. A unilateral deviation of ``p`` to ``o'`` therefore pays
``threshold``, which is less than ``u(p, A(p))`` (``A(p)`` is admissible);
deviating to ``none`` pays ``threshold`` too. No player gains. ∎

**Uniqueness.** With distinct keys (always: ties are broken by ids) the
stable matching is unique, whatever algorithm finds it: the first pair in
key order must be in every stable matching (otherwise it blocks), and
removing it (one unit of its option's capacity, its player) leaves a smaller
game of the same kind -- induction. So two robots holding the same utility
table agree on the answer, whether or not they run this solver.

Why this solver and not the optimum (e.g. Hungarian)
----------------------------------------------------
The honest reasons, in order of weight:

1. *Decentralised agreement.* Every robot solves its own copy of the game,
   from its own focused map, with no negotiation round. The greedy answer is
   the unique stable one, and it changes *locally* when the tables differ
   slightly: a perturbation that swaps two adjacent keys only changes the
   choices of the players whose pairs come after the swap and depend on it.
   A maximum-weight matching is a global optimum: a tiny difference
   between two robots' estimates can flip an alternating path and reassign
   many robots at once, so two robots with slightly different maps can be
   told different things for *every* role, and its ties (equal sums) are
   broken by implementation details, not by a rule both robots share.
2. *Stability is what robots need.* Each robot acts in its own interest
   under shared utilities; the optimum may leave a player who would rather
   take an option whose holder values it less -- a blocking pair, which a
   reactive robot would "fix" by defecting. The greedy answer has none.
3. *Cheap, bounded work.* Greedy is ``O(|P|·|O| log(|P|·|O|))`` with a
   small constant; Hungarian is ``O(n^3)`` with ``n = max(|P|, |O|)``. The
   Selector charges the work as on-board computation (below), and the
   robot re-solves every selection cycle.
4. *The cost.* Greedy is not optimal in total utility: it guarantees at
   least half of the maximum-weight matching (the classic bound for greedy
   matching), no more. And no solver makes robots with *different* maps
   agree in every case -- that safety comes from the explicit handshake of
   protocol (``behaviours/recruit.yaml``: at most one confirm per call); the game only
   makes conflicting choices rare.

The work charged (bounded on-board computation)
-----------------------------------------------
:attr:`Assignment.work` is what the Selector charges for one solve, in
"operations":

``work = evaluations + comparisons`` where

* ``evaluations = |P| · |O|`` -- one call of ``u`` per pair, always (none is
  free: its utility is the constant ``threshold``);
* ``comparisons = sort_charge(n) + scanned``, with ``n`` the number of
  admissible pairs, ``sort_charge(n) = n · ceil(log2 n)`` for ``n >= 2``
  (0 otherwise) -- an upper bound on a merge sort's comparisons, *charged*
  rather than measured so that it is the same for every input order and
  every Python version -- and ``scanned`` the pairs the greedy scan looked
  at before every player was assigned or every option full.

The work grows with the number of mates reasoned about (``|P|``) and of
options in view (``|O|``): focusing the map shrinks both, which is how focus
bounds the computation of section 3.5.

Under bounded computation (a scenario's ``compute:`` section,
:mod:`mapfocus.lang.compute`) the two counts are priced apart, as
``game_evaluation`` and ``game_comparison``, and the decision that played
the game (:meth:`~mapfocus.lang.selector.Decision.tally`) or the protocol's
offer game in the tree charges them to the robot's one processor.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

__all__ = ["Assignment", "Capacity", "Utility", "blocking_pairs", "solve", "sort_charge"]

#: ``u(player, option)``: how much ``player`` gains by taking ``option``.
Utility = Callable[[str, str], float]
#: One capacity for every option, or a capacity per option id (missing: 1).
Capacity = int | Mapping[str, int]


def sort_charge(n: int) -> int:
    """The comparisons charged for sorting ``n`` keys: ``n * ceil(log2 n)``.

    >>> [sort_charge(n) for n in (0, 1, 2, 3, 4, 5, 8)]
    [0, 0, 2, 6, 8, 15, 24]
    """
    return n * math.ceil(math.log2(n)) if n >= 2 else 0


@dataclass(frozen=True)
class Assignment:
    """The solution of one game: who takes what, and what it cost.

    ``pairs`` lists the chosen ``(player, option, utility)`` in the order the
    greedy scan took them (best first).
    """

    pairs: tuple[tuple[str, str, float], ...]
    players: tuple[str, ...]
    options: tuple[str, ...]
    evaluations: int
    comparisons: int
    _by_player: dict[str, tuple[str, float]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_player = {p: (o, u) for p, o, u in self.pairs}
        object.__setattr__(self, "_by_player", by_player)

    @property
    def work(self) -> int:
        """Utility evaluations plus comparisons: the Selector's charge."""
        return self.evaluations + self.comparisons

    def choice(self, player: str) -> str | None:
        """The option ``player`` takes, or None (the option "none")."""
        got = self._by_player.get(player)
        return None if got is None else got[0]

    def utility_of(self, player: str, threshold: float = 0.0) -> float:
        """What ``player`` gets: its pair's utility, or ``threshold`` for none."""
        got = self._by_player.get(player)
        return threshold if got is None else got[1]

    def holders(self, option: str) -> tuple[str, ...]:
        """The players that take ``option``, best first."""
        return tuple(p for p, o, _ in self.pairs if o == option)


def solve(
    players: Iterable[str],
    options: Iterable[str],
    utility: Utility,
    capacity: Capacity = 1,
    *,
    threshold: float = 0.0,
) -> Assignment:
    """The greedy stable assignment of ``players`` to ``options`` (see module doc).

    Duplicate ids are taken once. ``utility`` must not return NaN (a NaN has
    no rank; :class:`ValueError`).

    >>> u = {("me", "call-1"): 3.0, ("me", "call-2"): 2.0,
    ...      ("r2", "call-1"): 5.0, ("r2", "call-2"): 1.0}
    >>> a = solve(["me", "r2"], ["call-1", "call-2"], lambda p, o: u[p, o])
    >>> a.choice("me"), a.choice("r2")          # r2 values call-1 more
    ('call-2', 'call-1')
    >>> solve(["me"], ["call-1"], lambda p, o: -1.0).choice("me") is None  # below none
    True
    """
    ps = tuple(sorted(set(players)))
    os_ = tuple(sorted(set(options)))
    admissible: list[tuple[float, str, str]] = []
    for p in ps:
        for o in os_:
            value = float(utility(p, o))
            if math.isnan(value):
                raise ValueError(f"utility({p!r}, {o!r}) is NaN")
            if value > threshold:
                admissible.append((-value, p, o))
    admissible.sort()  # the priority key: utility descending, then player, then option
    pairs, scanned = _scan(admissible, len(ps), _room(os_, capacity))
    return Assignment(tuple(pairs), ps, os_, len(ps) * len(os_),
                      sort_charge(len(admissible)) + scanned)


def _room(options: Sequence[str], capacity: Capacity) -> dict[str, int]:
    if isinstance(capacity, int):
        room = dict.fromkeys(options, capacity)
    else:
        room = {o: capacity.get(o, 1) for o in options}
    if any(c < 0 for c in room.values()):
        raise ValueError("capacities must be >= 0")
    return room


def _scan(ranked: Sequence[tuple[float, str, str]], n_players: int,
          room: dict[str, int]) -> tuple[list[tuple[str, str, float]], int]:
    """One pass over the ranked pairs; stops once nothing more can be taken."""
    taken: set[str] = set()
    pairs: list[tuple[str, str, float]] = []
    open_slots = sum(room.values())
    scanned = 0
    for neg, p, o in ranked:
        if len(taken) == n_players or open_slots == 0:
            break  # every later pair would be refused: stop charging
        scanned += 1
        if p in taken or room[o] == 0:
            continue
        room[o] -= 1
        open_slots -= 1
        taken.add(p)
        pairs.append((p, o, -neg))
    return pairs, scanned


def blocking_pairs(
    assignment: Assignment,
    utility: Utility,
    capacity: Capacity = 1,
    *,
    threshold: float = 0.0,
) -> list[tuple[str, str]]:
    """Every ``(player, option)`` that would gain by deviating: empty for a
    stable assignment (the check of the module's claim, by brute force).

    A deviation gains when the player strictly prefers the option (by the
    priority key; none ranks after every admissible pair) and the option has
    room or a holder the player outranks.

    >>> u = lambda p, o: {"r1": 2.0, "r2": 1.0}[p]
    >>> bad = Assignment((("r2", "x", 1.0),), ("r1", "r2"), ("x",), 2, 0)
    >>> blocking_pairs(bad, u), blocking_pairs(solve(["r1", "r2"], ["x"], u), u)
    ([('r1', 'x')], [])
    """
    room = _room(assignment.options, capacity)

    def key(p: str, o: str) -> tuple[float, str, str]:
        return (-float(utility(p, o)), p, o)

    out: list[tuple[str, str]] = []
    for p in assignment.players:
        mine = assignment.choice(p)
        for o in assignment.options:
            if o == mine or not utility(p, o) > threshold:
                continue
            if mine is not None and key(p, o) > key(p, mine):
                continue  # p prefers what it has
            holders = assignment.holders(o)
            if len(holders) < room[o] or any(key(q, o) > key(p, o) for q in holders):
                out.append((p, o))
    return out

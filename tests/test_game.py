"""The mates game (mapfocus.lang.game): hand-checked games, then properties -- the
greedy answer is a pure Nash equilibrium / stable matching, the unique one,
independent of input order, and its work is counted as documented."""

from __future__ import annotations

import itertools
import math
import random
from collections.abc import Callable, Mapping

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mapfocus.lang.game import Assignment, blocking_pairs, solve, sort_charge

Table = Mapping[tuple[str, str], float]


def table_utility(table: Table) -> Callable[[str, str], float]:
    return lambda p, o: table[p, o]


# -- hand-checked games ------------------------------------------------------------------
def test_the_better_placed_robot_answers_the_call() -> None:
    u = table_utility({("r1", "call"): -3.0, ("r2", "call"): -1.0})
    a = solve(["r1", "r2"], ["call"], u, threshold=-10)
    assert (a.choice("r1"), a.choice("r2")) == (None, "call")
    assert a.holders("call") == ("r2",)
    assert a.utility_of("r1", threshold=-10) == -10 and a.utility_of("r2") == -1.0


def test_equal_utilities_go_to_the_smaller_robot_id_then_option_id() -> None:
    u = table_utility({(p, o): 1.0 for p in ("r2", "r1") for o in ("b", "a")})
    a = solve(["r2", "r1"], ["b", "a"], u)
    assert a.pairs == (("r1", "a", 1.0), ("r2", "b", 1.0))


def test_capacity_lets_several_players_take_one_option() -> None:
    u = table_utility({("r1", "i"): 3.0, ("r2", "i"): 2.0, ("r3", "i"): 1.0})
    a = solve(["r1", "r2", "r3"], ["i"], u, capacity=2)
    assert a.holders("i") == ("r1", "r2") and a.choice("r3") is None
    per_option = solve(["r1", "r2", "r3"], ["i"], u, capacity={"i": 3})
    assert per_option.holders("i") == ("r1", "r2", "r3")


def test_nobody_takes_an_option_worth_no_more_than_none() -> None:
    u = table_utility({("r1", "a"): 0.0, ("r1", "b"): -1.0})
    assert solve(["r1"], ["a", "b"], u).choice("r1") is None  # 0 is not > threshold 0
    assert solve(["r1"], ["a", "b"], u, threshold=-0.5).choice("r1") == "a"


def test_greedy_is_stable_not_optimal() -> None:
    # The documented cost: the optimum (r1->b, r2->a, total 4) is not stable,
    # since r1 prefers a and outranks r2 there; greedy gives the stable r1->a.
    u = table_utility({("r1", "a"): 3.0, ("r1", "b"): 2.0,
                       ("r2", "a"): 2.0, ("r2", "b"): 0.0})
    a = solve(["r1", "r2"], ["a", "b"], u)
    assert (a.choice("r1"), a.choice("r2")) == ("a", None)
    optimum = Assignment((("r1", "b", 2.0), ("r2", "a", 2.0)), ("r1", "r2"), ("a", "b"), 4, 0)
    assert blocking_pairs(optimum, u) == [("r1", "a")]
    assert blocking_pairs(a, u) == []


def test_work_of_a_hand_checked_game() -> None:
    u = table_utility({("r1", "a"): 2.0, ("r1", "b"): 1.0, ("r2", "a"): 1.5, ("r2", "b"): -1.0})
    a = solve(["r1", "r2"], ["a", "b"], u)
    # 4 evaluations; 3 admissible pairs, sorted for 3 * ceil(log2 3) = 6; the
    # scan takes (r1, a), refuses (r2, a) (a is full) and (r1, b) (r1 has a):
    # 3 scanned. r2's only other pair, (r2, b), is not admissible.
    assert (a.evaluations, a.comparisons, a.work) == (4, 6 + 3, 13)
    assert a.choice("r2") is None


def test_no_players_or_no_options_is_no_work_beyond_evaluations() -> None:
    assert solve([], ["a"], lambda p, o: 1.0).work == 0
    assert solve(["r1"], [], lambda p, o: 1.0).work == 0


def test_a_nan_utility_is_refused() -> None:
    with pytest.raises(ValueError, match="NaN"):
        solve(["r1"], ["a"], lambda p, o: math.nan)


def test_sort_charge_is_n_ceil_log2_n() -> None:
    assert [sort_charge(n) for n in range(6)] == [0, 0, 2, 6, 8, 15]


# -- properties ----------------------------------------------------------------------------
PLAYERS = [f"r{i}" for i in range(7)]
OPTIONS = [f"o{i}" for i in range(5)]


@st.composite
def games(draw: st.DrawFn, *, distinct: bool = False, max_p: int = 7,
          max_o: int = 5) -> tuple[list[str], list[str], dict[tuple[str, str], float], int]:
    ps = draw(st.lists(st.sampled_from(PLAYERS[:max_p]), min_size=0, max_size=max_p,
                       unique=True))
    os_ = draw(st.lists(st.sampled_from(OPTIONS[:max_o]), min_size=0, max_size=max_o,
                        unique=True))
    pairs = [(p, o) for p in ps for o in os_]
    if distinct:
        values = draw(st.permutations(list(range(-len(pairs), len(pairs), 2)))) if pairs else []
        table = {pair: float(v) for pair, v in zip(pairs, values, strict=True)}
    else:  # small integers: many ties, to exercise the tie-breaking
        table = {pair: float(draw(st.integers(-3, 3))) for pair in pairs}
    capacity = draw(st.integers(1, 3))
    return ps, os_, table, capacity


def brute_force_deviations(a: Assignment, table: Table, capacity: int) -> list[tuple[str, str]]:
    """Deviations that pay, from the game's definition (independent of game.py):
    player ``p`` moves to option ``o`` and gets ``u(p, o)`` if ``o`` has room
    or ``p`` outranks one of its holders (higher utility, or equal and smaller
    id), else nothing (the none-payoff 0); it gains if that beats what it has."""
    out = []
    for p in a.players:
        mine = a.choice(p)
        now = 0.0 if mine is None else table[p, mine]
        for o in a.options:
            if o == mine:
                continue
            holders = a.holders(o)
            gets_it = len(holders) < capacity or any(
                table[p, o] > table[q, o] or (table[p, o] == table[q, o] and p < q)
                for q in holders)
            payoff = table[p, o] if gets_it else 0.0
            if payoff > now:
                out.append((p, o))
    return out


@given(games())
def test_the_greedy_answer_is_a_pure_nash_equilibrium(
        game: tuple[list[str], list[str], dict[tuple[str, str], float], int]) -> None:
    ps, os_, table, cap = game
    a = solve(ps, os_, table_utility(table), capacity=cap)
    assert brute_force_deviations(a, table, cap) == []
    assert blocking_pairs(a, table_utility(table), cap) == []
    for o in os_:
        assert len(a.holders(o)) <= cap
    assert len({p for p, _, _ in a.pairs}) == len(a.pairs)  # one option per player
    assert all(u > 0.0 for _, _, u in a.pairs)  # only admissible pairs


@given(games(), st.randoms(use_true_random=False))
def test_the_answer_does_not_depend_on_the_input_order(
        game: tuple[list[str], list[str], dict[tuple[str, str], float], int],
        rnd: random.Random) -> None:
    ps, os_, table, cap = game
    base = solve(ps, os_, table_utility(table), capacity=cap)
    shuffled_p, shuffled_o = ps[:], os_[:]
    rnd.shuffle(shuffled_p)
    rnd.shuffle(shuffled_o)
    again = solve(shuffled_p + shuffled_p[:1], shuffled_o, table_utility(table), capacity=cap)
    assert again.pairs == base.pairs
    assert again.work == base.work


@given(games())
def test_work_is_the_evaluations_plus_the_documented_comparisons(
        game: tuple[list[str], list[str], dict[tuple[str, str], float], int]) -> None:
    ps, os_, table, cap = game
    calls = 0

    def counted(p: str, o: str) -> float:
        nonlocal calls
        calls += 1
        return table[p, o]

    a = solve(ps, os_, counted, capacity=cap)
    n = sum(1 for v in table.values() if v > 0.0)
    assert a.evaluations == calls == len(ps) * len(os_)
    scanned = a.comparisons - sort_charge(n)
    assert len(a.pairs) <= scanned <= n
    assert a.work == len(ps) * len(os_) + sort_charge(n) + scanned


@given(games(distinct=True, max_p=4, max_o=3))
def test_with_distinct_utilities_the_stable_matching_is_unique(
        game: tuple[list[str], list[str], dict[tuple[str, str], float], int]) -> None:
    ps, os_, table, _ = game
    cap = 1
    a = solve(ps, os_, table_utility(table), capacity=cap)
    stable = []
    for choice in itertools.product([None, *os_], repeat=len(ps)):
        taken = [o for o in choice if o is not None]
        if len(taken) != len(set(taken)):
            continue
        if any(o is not None and table[p, o] <= 0 for p, o in zip(ps, choice, strict=True)):
            continue
        pairs = tuple(sorted(((p, o, table[p, o]) for p, o in zip(ps, choice, strict=True)
                              if o is not None), key=lambda x: -x[2]))
        cand = Assignment(pairs, tuple(sorted(ps)), tuple(sorted(os_)), 0, 0)
        if not blocking_pairs(cand, table_utility(table), cap):
            stable.append(sorted(pairs))
    assert stable == [sorted(a.pairs)]


def test_fewer_mates_reasoned_about_cost_less_work() -> None:
    # Focus shrinks the game: the same options with 2 of the 6 mates.
    u = table_utility({(p, o): float((i * 7 + j * 3) % 5 + 1)
                       for i, p in enumerate(PLAYERS[:6]) for j, o in enumerate(OPTIONS)})
    wide = solve(PLAYERS[:6], OPTIONS, u)
    focused = solve(PLAYERS[:2], OPTIONS, u)
    assert focused.evaluations == 10 < wide.evaluations == 30
    assert focused.work < wide.work

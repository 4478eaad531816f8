"""The py_trees status values, as module constants: the one place they are aliased.

Hot code (leaves, compiled ticks) compares statuses every tick; an enum
member read through its class (``Status.SUCCESS``) costs about twenty reads
of a module global, so modules import these names instead of spelling the
aliases themselves.

>>> SUCCESS is Status.SUCCESS, RUNNING.value
(True, 'RUNNING')

It also holds the one table from py_trees' statuses to BehaviorTree.CPP's
``NodeStatus`` codes (and their names), which the Groot2 monitor, ``.btlog``,
the state log, the MCAP log and the replay page all write: INVALID (never
ticked, or stopped: py_trees' reset) is BT.CPP's IDLE; the three others mean
the same in both.

>>> {s.name: BTCPP_CODES[s] for s in Status}
{'SUCCESS': 2, 'FAILURE': 3, 'RUNNING': 1, 'INVALID': 0}
>>> BTCPP_NAMES[BTCPP_CODES[INVALID]]
'IDLE'
"""

from __future__ import annotations

from collections.abc import Mapping

from py_trees.common import Status

__all__ = ["BTCPP_CODES", "BTCPP_NAMES", "FAILURE", "INVALID", "RUNNING", "SUCCESS", "Status"]

SUCCESS, FAILURE, RUNNING, INVALID = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID

#: BehaviorTree.CPP's NodeStatus values by name (IDLE 0 ... SKIPPED 4).
BTCPP_NAMES: Mapping[int, str] = {0: "IDLE", 1: "RUNNING", 2: "SUCCESS", 3: "FAILURE",
                                  4: "SKIPPED"}
#: py_trees -> BT.CPP (see the module's docstring).
BTCPP_CODES: Mapping[Status, int] = {SUCCESS: 2, FAILURE: 3, RUNNING: 1, INVALID: 0}

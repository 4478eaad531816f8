"""The py_trees status values, as module constants: the one place they are aliased.

Hot code (leaves, compiled ticks) compares statuses every tick; an enum
member read through its class (``Status.SUCCESS``) costs about twenty reads
of a module global, so modules import these names instead of spelling the
aliases themselves.

>>> SUCCESS is Status.SUCCESS, RUNNING.value
(True, 'RUNNING')
"""

from __future__ import annotations

from py_trees.common import Status

__all__ = ["FAILURE", "INVALID", "RUNNING", "SUCCESS", "Status"]

SUCCESS, FAILURE, RUNNING, INVALID = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.INVALID

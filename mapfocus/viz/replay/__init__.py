"""The browser replay of a run, and the same page live while a run steps.

``mapfocus replay DIR`` serves a run's ``--out`` folder on a local page;
``mapfocus run ... --live`` serves the same page while the simulation runs.

What is here
    * :mod:`mapfocus.viz.replay.data` -- a run folder read and checked
      (``trace.jsonl``, ``focus.json``, the state log when there is one),
      indexed by time: what the page's JSON endpoints answer.
    * :mod:`mapfocus.viz.replay.server` -- a stdlib
      :class:`~http.server.ThreadingHTTPServer` on 127.0.0.1 serving the page
      (HTML, JS and CSS shipped in ``static/``: no CDN, no external font, it
      works offline), the JSON endpoints and, live, server-sent events.
    * :mod:`mapfocus.viz.replay.live` -- the run observer of ``--live``: it
      takes every trace record as the run writes it and feeds the server.

What it may import
    The standard library and the layers below ``viz`` (it reads the outputs
    of :mod:`mapfocus.sim`); never matplotlib (the page draws in the browser)
    nor the layers above.

>>> import mapfocus.viz.replay
>>> mapfocus.viz.replay.__all__
[]
"""

__all__: list[str] = []

"""``arianna serve``: the live venue server (protocol 1, ``PROTOCOL.md``).

* :mod:`runtime.serve.protocol`: limits and message validation; :mod:`runtime.serve.messages`:
  what the server sends; :mod:`runtime.serve.timing`: the client clock and the in-order merge;
* :mod:`runtime.serve.walk`: one navigator and its optional recording; :mod:`runtime.serve.session`:
  one visitor's session; :mod:`runtime.serve.app`: the aiohttp application;
* :mod:`runtime.serve.client`: a client that replays a recording (tests, load generator).

The web stack (aiohttp) is imported only by ``app`` and ``client``: ``import runtime`` stays light.
"""

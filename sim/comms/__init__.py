"""Communication: who hears whom, when.

- ``topology.py``: prescribed topologies and the switching signal σ(t) (Sec. II-A);
- ``edges.py``: graphs as edge lists, a message round's links;
- ``links.py``: the link models registered for ``comms.model``;
- ``acoustic.py``, ``optical.py``: the shared acoustic channel and short-range optical links;
- ``network.py``: range-limited, lossy, periodic, delayed messages, as events;
- ``sums.py``: a delivery's sums into each receiver, link by link in edge order;
- ``nearest.py``: the K nearest heard senders (the safety filter's buffer slots).
"""

"""The diagram's evaluation order (diagrams/model/diagram.py): Kahn's order, the earliest
block first among those ready, the same as networkx's lexicographical_topological_sort;
a cycle gives none (the algebraic loop's error)."""
from __future__ import annotations

import random

import networkx as nx

from gaitflow.diagrams.model.diagram import lexicographic_topological_order


def test_the_order_is_networkx_lexicographic_topological_sort_and_a_cycle_has_none():
    rng = random.Random(7)
    for _ in range(200):
        n = rng.randint(1, 12)
        nodes = [f"b{i}" for i in rng.sample(range(50), n)]
        perm = rng.sample(nodes, n)                       # a hidden order the edges respect
        edges = list(dict.fromkeys((perm[i], perm[j]) for i in range(n) for j in range(i + 1, n)
                                   if rng.random() < 0.3))
        g = nx.DiGraph()
        g.add_nodes_from(nodes)
        g.add_edges_from(edges)
        rank = {v: i for i, v in enumerate(nodes)}
        assert lexicographic_topological_order(nodes, edges) == list(
            nx.lexicographical_topological_sort(g, key=rank.__getitem__))
        if edges:
            a, b = edges[rng.randrange(len(edges))]
            assert lexicographic_topological_order(nodes, edges + [(b, a)]) is None

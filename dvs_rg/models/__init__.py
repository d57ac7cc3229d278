"""Networks: the graph state encoder (paper Eq. 19-20), MLP heads and the actor/critic builder."""

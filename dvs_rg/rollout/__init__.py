"""Episodes of any method: the action path that posts its limits, the one episode runner (serial, processes or Ray), the journal that keeps finished episodes, the studies' episode cache."""

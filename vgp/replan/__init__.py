"""Execution monitoring and replanning (paper §2): the loop, the replanner, the plan base."""

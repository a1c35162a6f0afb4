"""How badly a policy can patrol: measurements on environments, growth along
a family, and the search for bad instances (`tripatrol env growth`,
`tripatrol worstcase`).

- patrol.py: cover time and the maximum refresh time after the first cover,
  through the kernel's run_graph (so `tripatrol sim` reproduces them);
- growth.py: ``measure_growth(family, policy, ks)`` and its fitted laws;
- search.py: ``search(policy, N)``, the worst-case search.

It runs patrols, so it sits above tripatrol.sim (and tripatrol.env, whose
environments it measures); docs/ENVIRONMENTS.md describes it.
"""

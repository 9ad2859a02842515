"""Problem setups of the chute solver (pyro2 style): analytic references, a manufactured
solution and a synthetic chute-like DEM input."""

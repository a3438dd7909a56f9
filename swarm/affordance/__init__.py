"""Choosing whom to imitate by affordance networks (§9): affordance tables, networks learned by
structural EM, their distances and the choice of the imitatee. Pure code."""

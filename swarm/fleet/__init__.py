"""Spawning, supervising and monitoring the processes of a fleet."""

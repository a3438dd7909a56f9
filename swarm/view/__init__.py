"""`swarm view`: a live web view of a fleet, and a player for recorded runs (feed.py, server.py)."""

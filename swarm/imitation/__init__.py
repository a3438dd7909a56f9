"""Sporadic imitation (§8): observation windows, frame transforms, recognition, integration."""

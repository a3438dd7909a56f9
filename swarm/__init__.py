"""Learning and imitation in heterogeneous robot groups (thesis in ../shared/thesis/)."""

__version__ = "0.1.0"

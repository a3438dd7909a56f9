"""What an importer credited the others' deliveries to (`swarm debug`'s import summary; pure)."""

from __future__ import annotations

from swarm.fleet.debug import credited


def rec(t, who, actions, r, holding):
    return {"t": t, "demonstrator": who, "actions": actions, "r": r, "holding": holding}


def test_each_delivery_is_credited_to_the_imported_interaction_with_its_reward():
    deliveries = [(100.0, "b1", "black"), (200.0, "b1", "red"), (300.0, "r2", "black"),
                  (400.0, "b1", "black")]
    imports = [
        # the black delivery credited to a carry to red (the observer did not see black)
        rec(100.5, "b1", ["approach_object", "approach_red"], [10.0, 9990.0], [False, True]),
        rec(201.0, "b1", ["approach_red"], [20.0], [True]),
        # another robot's episode at the time of r2's delivery does not count for it
        rec(300.3, "b1", ["approach_black"], [9000.0], [True]),
        # imported too late: not this delivery's
        rec(403.0, "b1", ["approach_black"], [9990.0], [True]),
    ]
    got = credited(deliveries, imports)
    assert got == {"black": {"approach_red (holding)": 1, "not imported": 2},
                   "red": {"approach_red (holding)": 1}}


def test_rewards_below_the_threshold_credit_nothing():
    got = credited([(10.0, "b1", "red")], [rec(10.2, "b1", ["approach_red"], [0.5], [True])])
    assert got == {"red": {"not imported": 1}}

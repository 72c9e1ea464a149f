"""The leg table of ``longtake plan``: labels naming other legs are summarised, the table stays
narrow on long plans."""
from __future__ import annotations

from types import SimpleNamespace

from longtake.reports.plots import LABELS_LISTED, format_leg_table, summarise_active


def test_labels_of_other_legs_are_listed_then_counted():
    assert summarise_active(()) == "-"
    assert summarise_active(("speed", "jerk")) == "speed,jerk"
    assert summarise_active(("acc@leg3", "speed", "acc@leg2")) == "speed,acc@leg2,acc@leg3"
    many = tuple(f"acc@leg{k}" for k in range(1, 83)) + ("jerk@leg7",)
    assert summarise_active(many) == "acc@82 legs,jerk@leg7"
    assert LABELS_LISTED == 2


def test_leg_table_of_a_leg_blocked_by_82_legs_is_narrow():
    leg = SimpleNamespace(index=1, name="W1", type="lock", duration_s=2.5,
                          active=tuple(f"acc@leg{k}" for k in range(2, 84)), max_speed=3.0, speed_limit=4.0,
                          max_acc=2.0, max_jerk=1.0, corridor_excursion_m=0.0)
    table = format_leg_table(SimpleNamespace(legs=(leg,)))
    assert "acc@82 legs" in table
    assert max(len(line) for line in table.splitlines()) < 120

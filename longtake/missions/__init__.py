"""Missions made in other tools, in and out: QGroundControl ``.plan``, Litchi CSV, DJI WPML (KMZ).

``read_mission`` reads any of the three into a :class:`Mission` (local ENU metres about a
geodetic home, each waypoint naming its source item); ``scenario_yaml`` writes it as a scenario
a person can edit; ``longtake import`` and ``longtake export`` are the command line.
"""

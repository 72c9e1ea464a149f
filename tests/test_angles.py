"""longtake.angles.wrap_angle, the one angle wrapping; the one table of controller names."""
import math

import numpy as np

from longtake.angles import wrap_angle


def test_wrap_angle_maps_onto_minus_pi_to_pi_and_keeps_the_angle():
    a = np.linspace(-20.0, 20.0, 4001)
    w = wrap_angle(a)
    assert w.shape == a.shape and np.all(w >= -math.pi) and np.all(w < math.pi)
    k = (a - w) / (2 * math.pi)  # a whole number of turns removed
    np.testing.assert_allclose(k, np.round(k), atol=1e-12)
    assert wrap_angle(math.pi) == -math.pi and wrap_angle(-math.pi) == -math.pi
    assert isinstance(wrap_angle(3.0), float) and wrap_angle(3.0) == 3.0
    assert wrap_angle(7.0) == 7.0 - 2 * math.pi
    # the same function everywhere it is needed
    from longtake.control import nmfc
    assert nmfc.wrap_angle is wrap_angle


def test_one_table_of_controller_names():
    """The scenario loader, the flight set-up and the controller factory read the same table."""
    from longtake import scenario
    from longtake.flight import setup as flight_setup
    from longtake.control.controllers import CONTROLLERS
    from longtake.control.heading import make_heading_controller

    assert scenario.CONTROLLERS is CONTROLLERS and flight_setup.CONTROLLER_VARIANTS is CONTROLLERS
    assert list(CONTROLLERS) == ["foh_mpc", "zoh_mpc", "full_rate_mpc", "pd"]
    for name, variant in CONTROLLERS.items():
        assert make_heading_controller(variant) is not None, name

"""longtake.angles.wrap_angle: the one angle wrapping, for scalars and arrays."""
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

"""Online wind estimate: a disturbance observer on the translational dynamics (drag model, Sec. III-B).

The position loop compensates the drag ``m lambda (v - v_wind)`` of the paper's first-order
friction model; without being told the wind it must estimate it. The translational model is

.. math::
    m \\dot v = f R e_3 - m g e_3 - m \\lambda (v - w) + m \\delta,

with ``f`` the collective thrust the controller applied, ``R`` the measured attitude, ``w`` the
wind and ``delta`` whatever the model leaves out (the believed mass is wrong, rotor lag). The
lumped disturbance acceleration ``d = lambda w + delta`` is estimated by a first-order
disturbance observer: the measured acceleration minus the modelled one is low-passed with time
constant ``tau``,

.. math::
    \\hat d_k = \\hat d_{k-1} + \\alpha \\Big(\\frac{v_k - v_{k-1}}{T_S}
        - \\big(\\tfrac{f_{k-1}}{m} \\bar b_3 - g e_3 - \\lambda \\bar v\\big) - \\hat d_{k-1}\\Big),
    \\quad \\alpha = 1 - e^{-T_S / \\tau},

(``bar``: the mean of the two ends of the control step), so ``d_hat`` follows ``d`` as a
first-order lag: a constant wind is within ``e^{-t/tau}`` of its value after ``t``. The wind
estimate is ``w_hat = d_hat / lambda``; the position loop's drag feedforward
``lambda (v_r - w_hat)`` then cancels ``d`` whole, the unmodelled part included (the vertical
estimate absorbs a mass error, acting as an integral term). The estimate of each axis is
bounded by ``wind_max`` (a spike in the measured velocity cannot ask for an absurd force).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["WindObserverParams", "WindObserver"]


@dataclass(frozen=True)
class WindObserverParams:
    """What the observer believes and how fast it follows.

    mass: the believed mass [kg]; drag: lambda [1/s] (> 0: with no drag the wind is not
    observable); gravity [m/s^2]; dt: control period T_S [s]; time_constant_s: tau, the lag of
    the estimate [s]; wind_max: bound on each axis of the wind estimate [m/s].
    """

    mass: float = 0.5
    drag: float = 0.25
    gravity: float = 9.81
    dt: float = 0.005
    time_constant_s: float = 0.5
    wind_max: float = 20.0

    def __post_init__(self) -> None:
        for name, lo in (("mass", 0.0), ("drag", 0.0), ("gravity", 0.0), ("dt", 0.0), ("time_constant_s", 0.0),
                         ("wind_max", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
                raise ValueError(f"WindObserverParams.{name} must be a finite number > {lo:g}, got {v!r}")
        if self.time_constant_s < 2 * self.dt:
            raise ValueError(f"WindObserverParams.time_constant_s must be at least 2 dt ({2 * self.dt:g} s), "
                             f"got {self.time_constant_s!r}")

    @property
    def alpha(self) -> float:
        """Gain of one step, ``1 - exp(-T_S / tau)``."""
        return 1.0 - math.exp(-self.dt / self.time_constant_s)


class WindObserver:
    """``reset(wind=)``, then ``step(v, b3, thrust) -> wind estimate (3,) [m/s]`` once per control step.

    ``step`` takes the measured velocity ``v`` (world, m/s) and body z axis ``b3`` (world) at
    the start of this control step and the collective thrust [N] applied over the step that has
    just ended (the sum of the rotor commands); the first call after a reset only records
    ``v`` and ``b3``. ``wind`` is the estimate the position loop should use now,
    ``disturbance`` the lumped acceleration ``d_hat`` [m/s^2].
    """

    def __init__(self, params: WindObserverParams | None = None) -> None:
        self.params = params if params is not None else WindObserverParams()
        self._alpha = self.params.alpha
        self.reset()

    def reset(self, wind=(0.0, 0.0, 0.0)) -> None:
        """Forget the history; start the estimate at ``wind`` [m/s] (the forecast, or zero)."""
        lam = self.params.drag
        self.disturbance = [lam * float(w) for w in wind]
        self._prev: tuple | None = None

    @property
    def wind(self) -> list[float]:
        """The wind estimate ``d_hat / lambda`` (3,) [m/s], each axis within +-wind_max."""
        P = self.params
        lim = P.wind_max
        out = []
        for d in self.disturbance:
            w = d / P.drag
            out.append(lim if w > lim else (-lim if w < -lim else w))
        return out

    def step(self, v, b3, thrust: float) -> list[float]:
        """Update with the velocity and body z axis now and the thrust applied since the last call.

        Args:
            v: measured velocity (3,) world [m/s].
            b3: measured body z axis (3,) world (unit).
            thrust: collective thrust commanded over the step that has just ended [N].

        Returns:
            The wind estimate (3,) [m/s] to use for this step's command.
        """
        v = (float(v[0]), float(v[1]), float(v[2]))
        b3 = (float(b3[0]), float(b3[1]), float(b3[2]))
        prev = self._prev
        if prev is not None:
            P = self.params
            v0, b0 = prev
            k = float(thrust) / P.mass * 0.5
            lam, dt, a = P.drag, P.dt, self._alpha
            d = self.disturbance
            lim = P.drag * P.wind_max
            new = []
            for i in range(3):
                a_meas = (v[i] - v0[i]) / dt
                a_model = k * (b0[i] + b3[i]) - lam * 0.5 * (v0[i] + v[i]) - (P.gravity if i == 2 else 0.0)
                di = d[i] + a * (a_meas - a_model - d[i])
                new.append(lim if di > lim else (-lim if di < -lim else di))
            self.disturbance = new
        self._prev = (v, b3)
        return self.wind

"""The math the scores are made of, on the camera's angles and on the frames: the framing error
and the POI's projection and marker (:mod:`~longtake.scoring.framing`), the jolts of the
camera's angular motion and of the image (:mod:`~longtake.scoring.jolts`). Below the flight
(:mod:`longtake.flight.score` scores a record with it) and the reports, which draw with it."""

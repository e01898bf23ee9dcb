"""Car-body accelerations of a run (ride comfort, recording): each car body's centre-of-gravity
acceleration, from the train element's per-step histories."""
from __future__ import annotations

import numpy as np

from .feature import Feature, Rows
from .histories import RawHistories
from .vehicle_kinds import CarModel


class CarBodies(Feature):
    """The car bodies of all cars (a car without one, e.g. a moving force, gives zeros)."""

    def __init__(self, cars: list[CarModel], stepper) -> None:
        self.cars = cars
        self.stepper = stepper        # the train element's per-step histories

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        nt = len(raw.t)
        raw.cars = tuple(car.name for car in self.cars)
        raw.car_acc = (np.stack([self.stepper.body_rows(car.car_body.body, raw.t) if car.car_body is not None
                                 else np.zeros((nt, 3)) for car in self.cars], axis=1)
                       if self.cars else np.zeros((nt, 0, 3)))

"""Car-body accelerations of a run (ride comfort, recording): one acceleration sensor at each car
body's centre of gravity."""
from __future__ import annotations

import exudyn as exu
import exudyn.itemInterface as eii
import numpy as np

from .feature import Feature, Rows
from .histories import RawHistories
from .vehicle_kinds import CarModel


class CarBodies(Feature):
    """The car bodies of all cars (a car without one, e.g. a moving force, gives zeros)."""

    def __init__(self, cars: list[CarModel]) -> None:
        self.cars = cars
        self._sensors: list[int | None] = []

    def add_sensors(self, mbs: exu.MainSystem) -> None:
        kind = exu.OutputVariableType.Acceleration
        self._sensors = []
        for car in self.cars:
            b = car.car_body
            if b is None:
                self._sensors.append(None)
            elif b.rigid:
                self._sensors.append(mbs.AddSensor(eii.SensorBody(bodyNumber=b.body, outputVariableType=kind,
                                                                  storeInternal=True)))
            else:
                self._sensors.append(mbs.AddSensor(eii.SensorNode(nodeNumber=b.node, outputVariableType=kind,
                                                                  storeInternal=True)))

    def collect(self, raw: RawHistories, rows: Rows) -> None:
        nt = len(raw.t)
        raw.cars = tuple(car.name for car in self.cars)
        raw.car_acc = (np.stack([rows(k) if k is not None else np.zeros((nt, 3)) for k in self._sensors], axis=1)
                       if self._sensors else np.zeros((nt, 0, 3)))

    @staticmethod
    def acceleration(mbs: exu.MainSystem, car: CarModel) -> np.ndarray:
        """The car body's acceleration now [m/s²] (the recording's frames)."""
        b = car.car_body
        if b.rigid:
            return np.asarray(mbs.GetObjectOutputBody(b.body, exu.OutputVariableType.Acceleration, [0.0, 0.0, 0.0]))
        return np.asarray(mbs.GetNodeOutput(b.node, exu.OutputVariableType.Acceleration))

"""Hover: climb to ``altitude`` (m, a mission parameter) where the UAV stands, and stay."""

import uavsim


class Hover(uavsim.Behaviour):
    def init(self, ctx: uavsim.Context) -> None:
        self.altitude_m = float(ctx.params.get("altitude", 1.0))

    def step(self, ctx: uavsim.Context) -> uavsim.Setpoint:
        return uavsim.GroundSpeedAndAltitude(altitude_m=self.altitude_m)

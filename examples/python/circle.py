"""Circle: fly round a circle of ``radius`` (m) about the start point at ``speed`` (m/s)
and ``altitude`` (m), facing along the track; the direction is ``clockwise`` (a boolean)."""

import math

import uavsim


class Circle(uavsim.Behaviour):
    def init(self, ctx: uavsim.Context) -> None:
        p = ctx.params
        self.radius_m = float(p.get("radius", 3.0))
        self.speed_m_s = float(p.get("speed", 1.0))
        self.altitude_m = float(p.get("altitude", 2.0))
        self.sign = -1.0 if p.get("clockwise", False) else 1.0
        x, y, _ = ctx.state.position_m
        # The circle's centre is `radius` east of the start: the UAV starts on it.
        self.centre = (x - self.radius_m, y)

    def step(self, ctx: uavsim.Context) -> uavsim.Setpoint:
        s = ctx.state
        if s.altitude_m < self.altitude_m - 0.3:
            return uavsim.GroundSpeedAndAltitude(altitude_m=self.altitude_m)
        x, y, _ = s.position_m
        dx, dy = x - self.centre[0], y - self.centre[1]
        angle = math.atan2(dy, dx)
        # Along the tangent, and back towards the circle in proportion to the error.
        tangent = angle + self.sign * math.pi / 2
        error_m = math.hypot(dx, dy) - self.radius_m
        vx_w = self.speed_m_s * math.cos(tangent) - error_m * math.cos(angle)
        vy_w = self.speed_m_s * math.sin(tangent) - error_m * math.sin(angle)
        # Speeds are in the yaw frame: x forward along the heading, y left.
        c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
        return uavsim.GroundSpeedAltitudeAndHeading(
            vx_m_s=c * vx_w + sn * vy_w,
            vy_m_s=-sn * vx_w + c * vy_w,
            altitude_m=self.altitude_m,
            yaw_rad=tangent,
        )

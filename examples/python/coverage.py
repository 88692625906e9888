"""A coverage sweep in Python: each UAV flies its own lanes (lawnmower) over the first area
to explore, takes a picture whenever the camera allows, and sends the pictures' ids to the
base station in picture reports; the world scores them once they arrive.

The UAVs split the area across its width by their rank (``rank``, ``of``); lanes are as far
apart as a picture is wide at ``altitude``."""

import math

import uavsim


class Sweep(uavsim.Behaviour):
    def init(self, ctx: uavsim.Context) -> None:
        p = ctx.params
        self.altitude_m = float(p.get("altitude", 8.0))
        self.speed_m_s = float(p.get("speed", 3.0))
        rank, of = int(p.get("rank", 0)), int(p.get("of", 1))
        area = ctx.areas[0]
        (cx, cy), (w, h) = area.center_m, area.size_m
        lane_m = 2 * ctx.camera.half_footprint_m(self.altitude_m) * 0.9
        left = cx - w / 2 + rank * w / of
        right = left + w / of
        # Waypoints of this UAV's strip: up and down lanes, east to west edges.
        self.waypoints = []
        x, up = left + lane_m / 2, True
        while x < right:
            ys = (cy - h / 2, cy + h / 2) if up else (cy + h / 2, cy - h / 2)
            self.waypoints += [(x, ys[0]), (x, ys[1])]
            x, up = x + lane_m, not up
        self.next = 0
        self.pending = []

    def step(self, ctx: uavsim.Context) -> uavsim.Setpoint:
        s = ctx.state
        try:
            self.pending.append(ctx.camera.take_picture())
        except uavsim.CameraError:
            pass  # too low or too soon: the camera says when it can
        if len(self.pending) >= 2 and ctx.radio.has_base_station:
            try:
                ctx.radio.report_to_base(self.pending, note={"tick": ctx.tick})
                self.pending = []
            except uavsim.RadioError:
                pass  # over the frame limit this tick: the next step tries again
        if self.next >= len(self.waypoints):
            return uavsim.GroundSpeedAndAltitude(altitude_m=self.altitude_m)
        tx, ty = self.waypoints[self.next]
        x, y, _ = s.position_m
        dx, dy = tx - x, ty - y
        d = math.hypot(dx, dy)
        if d < 0.5:
            self.next += 1
        v = min(self.speed_m_s, d) / max(d, 1e-9)
        c, sn = math.cos(s.yaw_rad), math.sin(s.yaw_rad)
        return uavsim.GroundSpeedAndAltitude(
            vx_m_s=v * (c * dx + sn * dy), vy_m_s=v * (-sn * dx + c * dy), altitude_m=self.altitude_m
        )


class Tally(uavsim.Station):
    """The base station, in Python too: it counts the reports that reach it."""

    def init(self, ctx: uavsim.StationContext) -> None:
        self.ids = set()

    def step(self, ctx: uavsim.StationContext) -> None:
        for report in ctx.radio.reports():
            self.ids.update(report.ids)

    def finish(self, ctx: uavsim.StationContext) -> None:
        print(f"uavsim python base station: {len(self.ids)} pictures reported", flush=True)

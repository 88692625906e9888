"""Radio chatter between Python UAVs and the Rust base station (`chatter` with
``json=true``): each UAV hovers, broadcasts its position every ``period`` (s) in the chatter
message's JSON form, reports it to the base station every ``reportEvery`` broadcasts, and
counts what it hears: other UAVs' positions and the base station's answers."""

import uavsim


class Chatter(uavsim.Behaviour):
    def init(self, ctx: uavsim.Context) -> None:
        self.period_ticks = max(1, round(float(ctx.params.get("period", 0.1)) * 400))
        self.report_every = int(ctx.params.get("reportEvery", 5))
        x, y, _ = ctx.state.position_m
        self.hold = (x, y, float(ctx.params.get("altitude", 1.0)))
        self.sent = 0
        self.heard = {}
        self.acks = 0

    def step(self, ctx: uavsim.Context) -> uavsim.Setpoint:
        for message in ctx.radio.inbox:
            body = message.json()
            if "Position" in body:
                self.heard[message.sender] = self.heard.get(message.sender, 0) + 1
            elif "Ack" in body:
                self.acks = body["Ack"]["reports"]
        if ctx.tick % self.period_ticks == 0:
            position = {"Position": {"position_m": list(ctx.state.position_m)}}
            ctx.radio.broadcast(position)
            self.sent += 1
            if self.sent % self.report_every == 0:
                ctx.radio.send_to_base(position)
        return uavsim.GroundSpeedAndAltitude(altitude_m=self.hold[2])

    def finish(self, ctx: uavsim.Context) -> None:
        heard = ", ".join(f"{k}: {v}" for k, v in sorted(self.heard.items()))
        print(
            f"uavsim python chatter {ctx.agent_id}: {self.sent} broadcasts, "
            f"the base station acknowledged {self.acks} reports; heard {heard or 'nobody'}",
            flush=True,
        )

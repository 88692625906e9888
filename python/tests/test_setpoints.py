"""Setpoints: one class per control mode, units in the names, every value checked."""

import math

import pytest

import uavsim


def test_each_mode_keeps_its_values():
    s = uavsim.GroundSpeedAltitudeAndHeading(1.0, -0.5, altitude_m=3.0, yaw_rad=0.25)
    assert (s.vx_m_s, s.vy_m_s, s.altitude_m, s.yaw_rad) == (1.0, -0.5, 3.0, 0.25)
    assert uavsim.GroundSpeedAndAltitude(altitude_m=2.0).vx_m_s == 0.0
    assert uavsim.GroundSpeedAndVertSpeed(vz_m_s=0.5).vz_m_s == 0.5
    assert uavsim.Attitude(0.1, -0.1, 1.0, 0.5).thrust == 0.5
    assert uavsim.Manual(0.5).roll == 0.0
    assert uavsim.Manual(0.5) == uavsim.Manual(0.5, 0.0, 0.0, 0.0)
    assert "altitude_m=2" in repr(uavsim.GroundSpeedAndAltitude(altitude_m=2.0))


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: uavsim.Manual(1.5), "throttle"),
        (lambda: uavsim.Manual(0.5, roll=-2.0), "roll"),
        (lambda: uavsim.Attitude(2.0, 0.0, 0.0, 0.5), "roll_rad"),
        (lambda: uavsim.Attitude(0.0, 0.0, 0.0, -0.1), "thrust"),
        (lambda: uavsim.GroundSpeedAndVertSpeed(vx_m_s=math.nan), "vx_m_s"),
        (lambda: uavsim.GroundSpeedAndAltitude(altitude_m=math.inf), "altitude_m"),
        (lambda: uavsim.GroundSpeedAndAltitude(5000.0, altitude_m=1.0), "vx_m_s"),
        (lambda: uavsim.GroundSpeedAltitudeAndHeading(altitude_m=1.0, yaw_rad=1e9), "yaw_rad"),
    ],
)
def test_values_out_of_range_are_refused_with_their_name(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_altitude_and_yaw_are_keywords():
    with pytest.raises(TypeError):
        uavsim.GroundSpeedAndAltitude(0.0, 0.0, 2.0)


def test_headings_and_yaws():
    assert uavsim.yaw_from_heading_deg(0.0) == pytest.approx(math.pi / 2)
    assert uavsim.yaw_from_heading_deg(90.0) == pytest.approx(0.0)
    assert uavsim.heading_deg_from_yaw(math.pi) == pytest.approx(270.0)


def test_every_mode_has_a_repr_of_its_fields_in_order():
    assert repr(uavsim.Manual(0.5, yaw=0.25)) == "Manual(throttle=0.5, roll=0, pitch=0, yaw=0.25)"
    assert (
        repr(uavsim.GroundSpeedAltitudeAndHeading(1.0, altitude_m=2.0, yaw_rad=0.5))
        == "GroundSpeedAltitudeAndHeading(vx_m_s=1, vy_m_s=0, altitude_m=2, yaw_rad=0.5)"
    )


def test_the_tilt_bound_is_a_quarter_turn_and_inclusive():
    edge = math.pi / 2
    assert uavsim.Attitude(edge, -edge, 0.0, 1.0).roll_rad == edge
    with pytest.raises(ValueError, match="pitch_rad"):
        uavsim.Attitude(0.0, math.nextafter(edge, 2.0), 0.0, 1.0)


def test_both_contexts_share_their_base_class():
    assert issubclass(uavsim.Context, uavsim.AgentContext)
    assert issubclass(uavsim.StationContext, uavsim.AgentContext)
    for name in ("tick", "time_s", "agent_id", "params", "areas", "camera", "radio", "rng"):
        assert hasattr(uavsim.AgentContext, name), name
    assert hasattr(uavsim.Context, "state") and hasattr(uavsim.Context, "sensors")
    assert hasattr(uavsim.StationContext, "position_m")
    assert not hasattr(uavsim.StationContext, "state")

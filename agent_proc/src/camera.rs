//! A UAV's downward camera, as its behaviour sees it: [`Camera::take_picture`] asks for a
//! picture of this tick. The request leaves with the tick's command; the world takes the
//! picture from the UAV's true pose and scores it by the id returned here, once a picture
//! report carrying it ([`crate::Radio::report_to_base`]) reaches the base station.

use model::camera::{CameraError, PictureId, check};
use model::coverage::CameraSpec;

/// One UAV's camera.
#[derive(Debug, Clone)]
pub struct Camera {
    spec: CameraSpec,
    agent_id: u32,
    tick: u64,
    altitude_m: f64,
    /// Pictures taken so far: the running number of the last.
    taken: u32,
    last_tick: Option<u64>,
    /// The running number of the picture taken this tick, for the command.
    this_tick: Option<u32>,
    run_over: bool,
}

impl Camera {
    /// The camera `spec` of the UAV `agent_id`, before its first tick.
    pub fn new(spec: CameraSpec, agent_id: u32) -> Self {
        Self {
            spec,
            agent_id,
            tick: 0,
            altitude_m: f64::NAN,
            taken: 0,
            last_tick: None,
            this_tick: None,
            run_over: false,
        }
    }

    /// The mission's camera: field of view, cell size, interval, minimum altitude.
    pub fn spec(&self) -> &CameraSpec {
        &self.spec
    }

    /// Takes a picture of the ground under the UAV at this tick. Refused below the mission's
    /// `pictureMinAltitude`, within `pictureInterval` of the last picture, and once the run is
    /// over. The id is the one the world gives the picture: (this UAV's id, its running
    /// number), since the world applies the same rule to the same state.
    pub fn take_picture(&mut self) -> Result<PictureId, CameraError> {
        if self.run_over {
            return Err(CameraError::RunOver);
        }
        check(&self.spec, self.tick, self.altitude_m, self.last_tick)?;
        self.taken += 1;
        self.last_tick = Some(self.tick);
        self.this_tick = Some(self.taken);
        Ok(PictureId {
            agent: self.agent_id,
            seq: self.taken,
        })
    }

    /// Pictures taken so far.
    pub fn pictures_taken(&self) -> u32 {
        self.taken
    }

    /// Starts `tick`, the UAV at `altitude_m` (its state's z).
    pub(crate) fn begin_tick(&mut self, tick: u64, altitude_m: f64) {
        self.tick = tick;
        self.altitude_m = altitude_m;
        self.this_tick = None;
    }

    /// The command's `picture` field for the tick: the running number taken, or 0.
    pub(crate) fn end_tick(&mut self) -> u32 {
        self.this_tick.take().unwrap_or(0)
    }

    /// The run is over (its `finish`): nothing taken now would leave.
    pub(crate) fn close(&mut self) {
        self.run_over = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_count_up_and_the_rules_refuse_before_anything_is_counted() {
        let mut camera = Camera::new(CameraSpec::default(), 7);
        camera.begin_tick(0, 1.0);
        assert!(matches!(
            camera.take_picture(),
            Err(CameraError::BelowMinAltitude { .. })
        ));
        assert_eq!(camera.end_tick(), 0);
        camera.begin_tick(400, 5.0);
        assert_eq!(camera.take_picture(), Ok(PictureId { agent: 7, seq: 1 }));
        // One picture a tick at most: the interval refuses the second.
        assert!(matches!(
            camera.take_picture(),
            Err(CameraError::TooSoon { .. })
        ));
        assert_eq!(camera.end_tick(), 1);
        camera.begin_tick(799, 5.0);
        assert!(camera.take_picture().is_err());
        camera.begin_tick(800, 5.0);
        assert_eq!(camera.take_picture(), Ok(PictureId { agent: 7, seq: 2 }));
        assert_eq!((camera.end_tick(), camera.pictures_taken()), (2, 2));
        camera.close();
        camera.begin_tick(2000, 5.0);
        assert_eq!(camera.take_picture(), Err(CameraError::RunOver));
    }
}

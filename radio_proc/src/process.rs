//! The radio's tick loop. Once every agent answered tick n the world hands over `state(n)`:
//! route what was sent at n with it, publish the inbox of tick n + 1 and the counters, and
//! tell the world, all while the world steps physics. Any other wake is the end of the run.

use crate::router::{Router, Uplink, WorldView};
use core::time::Duration;
use model::mission::RadioLaunch;
use model::wire::{AgentStatus, RunPhase};
use protocol::radio_link::RadioLink;
use protocol::{ipc, signals};
use std::process::ExitCode;

/// How long one wait lasts before the loop checks for termination requests and its parent.
const WAIT_SLICE: Duration = Duration::from_millis(100);

/// Why the radio process stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RadioError {
    /// Its launch, joining the run, the world's radio services or a transfer failed.
    #[error(transparent)]
    Attach(#[from] protocol::attach::AttachError),
    /// The mission's terrain or an obstacle could not be loaded for the line of sight (the
    /// world loaded it a moment before: the file changed).
    #[error("line of sight: {0}")]
    Geometry(#[from] mission::obj::GeometryError),
    /// The world's batch of uplinks could not be read (the world writes it: a bug).
    #[error("the uplink batch of tick {0} is torn: {1}")]
    Batch(u64, model::radio::WireError),
}

protocol::attach_error_conversions!(RadioError);

/// `uavsim radio`: runs until the world ends the run; returns the exit code.
pub fn run() -> ExitCode {
    // The world hands its levels down as RUST_LOG.
    protocol::logging::init("uavsim radio", 0);
    let launch: Result<RadioLaunch, _> = model::mission::read_launch();
    let launch = match launch {
        Ok(l) => l,
        Err(e) => {
            log::error!("{e}");
            return ExitCode::from(2);
        }
    };
    match run_launch(&launch) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            log::error!("{e}");
            ExitCode::FAILURE
        }
    }
}

fn run_launch(launch: &RadioLaunch) -> Result<(), RadioError> {
    let parent = signals::parent_pid();
    let ipc::Joined { config, node, ns } = ipc::join_run(
        &launch.ipc_prefix,
        &ipc::radio_node_name(&launch.run_name),
        &launch.run_name,
    )?;
    if !signals::terminate_with_parent(parent).map_err(ipc::JoinError::Signals)? {
        return Ok(());
    }
    let agents = launch.uav_ids.len() + usize::from(launch.base_station.is_some());
    let link = RadioLink::open(&node, &ns, agents)?;
    let mut router = Router::new(
        launch.radio,
        launch.seed,
        launch.uav_ids.clone(),
        launch.base_station,
    );
    let mut uplinks: Vec<Uplink> = Vec::new();
    let mut view = WorldView::default();
    let mut last_tick: Option<u64> = None;

    if let Some(world) = &launch.world
        && launch
            .radio
            .propagation
            .phy()
            .is_some_and(|phy| phy.line_of_sight)
    {
        let geometry = mission::obj::Geometry::load(world)?;
        router.set_sight(crate::sight::Sight::new(&geometry));
    }
    let next_due = router.next_due_tick();
    let (counters, channels) = router.stats();
    link.publish_stats(
        protocol::radio_link::RADIO_READY_TICK,
        next_due,
        counters,
        channels,
    )?;
    link.signal_done()?;
    loop {
        let woken = link.wait(WAIT_SLICE)?;
        let signalled = signals::termination_signal().is_some();
        if (!woken || signalled) && signals::parent_pid() != parent {
            drop(link);
            ipc::cleanup_after_world(&config, &launch.ipc_prefix, &launch.run_name);
            return Ok(());
        }
        if signalled {
            return Ok(());
        }
        if let Some(sample) = link.take_route()? {
            let header = *sample.user_header();
            // Saturating: a state of tick u64::MAX (never reached) is no overflow.
            // The next barrier (the next tick at 400 Hz), for which it fills the inboxes.
            let now = header
                .tick
                .saturating_add(u64::from(launch.control_period_ticks.max(1)));
            if last_tick.is_none_or(|t| now > t) {
                view.positions_m.clear();
                view.alive.clear();
                for body in sample.payload() {
                    view.positions_m.push(body.position_m);
                    view.alive.push(body.status() == AgentStatus::Alive);
                }
                view.base_alive = header.base_station_status() == Some(AgentStatus::Alive);
                drop(sample);
                // The buffers of earlier ticks' uplinks are filled again, not reallocated.
                let mut count = 0;
                link.take_uplinks(header.tick, |h, payload| {
                    if count == uplinks.len() {
                        uplinks.push(Uplink::default());
                    }
                    let uplink = &mut uplinks[count];
                    uplink.header = *h;
                    uplink.payload.clear();
                    uplink.payload.extend_from_slice(payload);
                    count += 1;
                })?
                .map_err(|e| RadioError::Batch(header.tick, e))?;
                if let Some((inbox, payload)) = router.step(now, &view, &mut uplinks[..count]) {
                    link.publish_inbox(inbox, payload)?;
                }
                let next_due = router.next_due_tick();
                let (counters, channels) = router.stats();
                link.publish_stats(now, next_due, counters, channels)?;
                link.signal_done()?;
                last_tick = Some(now);
            }
        }
        // Wakes merge: the one that ended the run may have come with the last route.
        if let Some(sample) = link.latest_state()?
            && !matches!(
                sample.user_header().phase().ok(),
                Some(RunPhase::Running | RunPhase::Paused)
            )
        {
            return Ok(());
        }
    }
}

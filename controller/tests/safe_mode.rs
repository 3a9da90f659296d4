//! The controller process, driven over the in-process bus: it requests a plan,
//! answers each state, and goes to safe mode (zero force) when state stops.

use granhop_bus::in_process::InProcess;
use granhop_bus::wire::same_message;
use granhop_bus::{
    control_phase, MotorCommand, Plan, PlanRequest, Publish, RobotState, Subscribe, Topic,
    Transport,
};
use granhop_config::{ClockMode, RunConfig};
use granhop_sim::HopWorld;
use std::time::Duration;

fn wait_for_subscribers(bus: &InProcess, topic: Topic) {
    assert!(
        bus.await_subscriber(topic, Duration::from_secs(10)),
        "controller never subscribed to {topic}"
    );
}

/// A controller process on its own thread, given a plan, and the test's ports
/// as the sim: states out, commands in.
struct Harness {
    bus: InProcess,
    commands: <InProcess as Transport>::Subscriber<MotorCommand>,
    states: <InProcess as Transport>::Publisher<RobotState>,
    controller: std::thread::JoinHandle<anyhow::Result<()>>,
}

impl Harness {
    fn start(stale_state_timeout_s: f64, mode: ClockMode) -> Self {
        let bus = InProcess::default();
        let requests = bus
            .subscriber::<PlanRequest>(Topic::PlanRequest)
            .expect("requests");
        let commands = bus
            .subscriber::<MotorCommand>(Topic::Command)
            .expect("commands");
        let mut cfg = RunConfig::default();
        cfg.controller.stale_state_timeout_s = stale_state_timeout_s;
        cfg.timing.mode = mode;
        let controller_bus = bus.clone();
        let controller =
            std::thread::spawn(move || granhop_controller::process::run(&controller_bus, &cfg));
        let request: PlanRequest = requests
            .receive_timeout(Duration::from_secs(10))
            .expect("bus")
            .expect("a plan request");
        let planned = granhop_planner::plan_for(&RunConfig::default(), request.impact_velocity_mps)
            .expect("plan");
        wait_for_subscribers(&bus, Topic::Plan);
        let plans = bus.publisher::<Plan>(Topic::Plan).expect("plans");
        plans
            .publish(&planned.to_message(0, request.seq, 0))
            .expect("publish plan");
        wait_for_subscribers(&bus, Topic::State);
        let states = bus.publisher::<RobotState>(Topic::State).expect("states");
        Self {
            bus,
            commands,
            states,
            controller,
        }
    }

    /// The RFT world's state at rest, as the message of tick `seq`.
    fn state(seq: u64) -> RobotState {
        let world = granhop_sim::RftWorld::new(&RunConfig::default()).expect("world");
        granhop_sim::Counters::default().stamp(world.robot_state(), seq)
    }

    fn send(&self, state: &RobotState) {
        self.states.publish(state).expect("state");
    }

    fn command(&self) -> MotorCommand {
        self.commands
            .receive_timeout(Duration::from_secs(10))
            .expect("bus")
            .expect("a command")
    }

    fn stop(self) {
        self.bus.request_termination();
        self.controller
            .join()
            .expect("controller thread")
            .expect("controller ends cleanly");
    }
}

/// In real time a state that stops coming means the world goes on without
/// control: the motor goes off.
#[test]
fn stale_state_puts_the_controller_in_safe_mode() {
    let h = Harness::start(0.05, ClockMode::RealTime);
    h.send(&Harness::state(0));
    let first = h.command();
    assert_eq!((first.seq, first.control_phase), (0, control_phase::STANCE));
    assert!(first.force_n.is_finite());

    // No more state: within the stale timeout (plus slack) a safe-mode command.
    let safe = h.command();
    assert_eq!(safe.control_phase, control_phase::SAFE);
    assert_eq!(safe.force_n, 0.0);
    // The state answered before safe mode, sent again, and a later state are
    // answered with zero force: safe mode latches, no earlier answer replays.
    for seq in [0, 1] {
        h.send(&Harness::state(seq));
        let after = h.command();
        assert_eq!(
            (after.seq, after.control_phase, after.force_n),
            (seq, control_phase::SAFE, 0.0)
        );
    }
    h.stop();
}

/// In lockstep no time passes in the world between states, so a late state
/// (a paused sim, a slow DEM tick) is waited for: no safe mode, and the next
/// state gets the law's answer.
#[test]
fn in_lockstep_a_late_state_is_waited_for() {
    let h = Harness::start(0.05, ClockMode::Lockstep);
    h.send(&Harness::state(0));
    let first = h.command();
    assert_eq!(first.control_phase, control_phase::STANCE);
    std::thread::sleep(Duration::from_millis(300));
    h.send(&Harness::state(1));
    let next = h.command();
    assert_eq!(
        (next.seq, next.control_phase),
        (1, control_phase::STANCE),
        "{next:?}"
    );
    assert!(next.force_n.is_finite());
    h.stop();
}

/// A state the sim sent again (its answer may have been lost) gets the first
/// answer again, bit for bit, and the next tick's answer is the one a single
/// copy would have given.
#[test]
fn a_repeated_state_gets_the_first_answer_again_and_changes_nothing_after() {
    let single = Harness::start(5.0, ClockMode::Lockstep);
    single.send(&Harness::state(0));
    let _ = single.command();
    single.send(&Harness::state(1));
    let next_single = single.command();
    single.stop();

    let h = Harness::start(5.0, ClockMode::Lockstep);
    h.send(&Harness::state(0));
    let first = h.command();
    h.send(&Harness::state(0));
    h.send(&Harness::state(0));
    for _ in 0..2 {
        let again = h.command();
        assert!(same_message(&again, &first), "{again:?} vs {first:?}");
    }
    h.send(&Harness::state(1));
    assert!(same_message(&h.command(), &next_single));
    h.stop();
}

//! The controller process, driven over the in-process bus: it requests a plan,
//! answers each state, and goes to safe mode (zero force) when state stops.

use granhop_bus::in_process::InProcess;
use granhop_bus::{
    control_phase, MotorCommand, Plan, PlanRequest, Publish, RobotState, Subscribe, Topic,
    Transport,
};
use granhop_config::RunConfig;
use granhop_sim::HopWorld;
use std::time::{Duration, Instant};

fn wait_for_subscribers<M: granhop_bus::transport::BusMessage>(bus: &InProcess, topic: Topic) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while bus.subscriber_count::<M>(topic).expect("count") == 0 {
        assert!(
            Instant::now() < deadline,
            "controller never subscribed to {topic}"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn stale_state_puts_the_controller_in_safe_mode() {
    let bus = InProcess::default();
    let requests = bus
        .subscriber::<PlanRequest>(Topic::PlanRequest)
        .expect("requests");
    let commands = bus
        .subscriber::<MotorCommand>(Topic::Command)
        .expect("commands");
    let mut cfg = RunConfig::default();
    cfg.controller.stale_state_timeout_s = 0.05;
    let controller_bus = bus.clone();
    let controller =
        std::thread::spawn(move || granhop_controller::process::run(&controller_bus, &cfg));

    let request: PlanRequest = requests
        .receive_timeout(Duration::from_secs(10))
        .expect("bus")
        .expect("a plan request");
    let planned = granhop_planner::plan_for(&RunConfig::default(), request.impact_velocity_mps)
        .expect("plan");
    wait_for_subscribers::<Plan>(&bus, Topic::Plan);
    let plans = bus.publisher::<Plan>(Topic::Plan).expect("plans");
    plans
        .publish(&planned.to_message(0, request.seq, 0))
        .expect("publish plan");

    wait_for_subscribers::<RobotState>(&bus, Topic::State);
    let states = bus.publisher::<RobotState>(Topic::State).expect("states");
    let world = granhop_sim::RftWorld::new(&RunConfig::default()).expect("world");
    let counters = granhop_sim::Counters::default();
    states
        .publish(&counters.stamp(world.robot_state(), 0))
        .expect("state");
    let first: MotorCommand = commands
        .receive_timeout(Duration::from_secs(10))
        .expect("bus")
        .expect("a command");
    assert_eq!((first.seq, first.control_phase), (0, control_phase::STANCE));
    assert!(first.force_n.is_finite());

    // No more state: within the stale timeout (plus slack) a safe-mode command.
    let safe: MotorCommand = commands
        .receive_timeout(Duration::from_secs(10))
        .expect("bus")
        .expect("safe command");
    assert_eq!(safe.control_phase, control_phase::SAFE);
    assert_eq!(safe.force_n, 0.0);
    // A state arriving later is still answered with zero force: safe mode latches.
    states
        .publish(&counters.stamp(world.robot_state(), 1))
        .expect("state");
    let after: MotorCommand = commands
        .receive_timeout(Duration::from_secs(10))
        .expect("bus")
        .expect("a command");
    assert_eq!(
        (after.control_phase, after.force_n),
        (control_phase::SAFE, 0.0)
    );

    bus.request_termination();
    controller
        .join()
        .expect("controller thread")
        .expect("controller ends cleanly");
}

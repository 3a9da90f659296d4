//! The planner process, driven over the in-process bus: a copy of the request
//! it answered last (sent again by a lockstep controller whose plan may have
//! been lost on a link that went down) gets the same plan again, not a new one.

use granhop_bus::in_process::InProcess;
use granhop_bus::{Plan, PlanRequest, Publish, Subscribe, Topic, Transport};
use granhop_config::RunConfig;
use std::time::{Duration, Instant};

/// A re-plan request of hop `hop` (numbered `seq`) from the RFT ground's rest.
fn request(seq: u64, hop: u32) -> PlanRequest {
    PlanRequest {
        seq,
        sim_time_ns: seq * 1_000_000,
        impact_velocity_mps: -0.2,
        body_height_m: 0.25,
        foot_height_m: 0.0,
        body_velocity_mps: -0.2,
        foot_velocity_mps: -0.2,
        surface_height_m: 0.0,
        hop_index: hop,
    }
}

/// The next plan on `plans`.
fn next_plan(plans: &impl Subscribe<Plan>) -> Plan {
    plans
        .receive_timeout(Duration::from_secs(30))
        .expect("bus")
        .expect("a plan")
}

#[test]
fn a_copy_of_the_request_answered_last_gets_the_same_plan_again() {
    let bus = InProcess::default();
    let plans = bus.subscriber::<Plan>(Topic::Plan).expect("plans");
    let planner_bus = bus.clone();
    let planner = std::thread::spawn(move || {
        granhop_planner::process::run(&planner_bus, &RunConfig::default())
    });
    let deadline = Instant::now() + Duration::from_secs(10);
    while bus
        .subscriber_count::<PlanRequest>(Topic::PlanRequest)
        .expect("count")
        == 0
    {
        assert!(Instant::now() < deadline, "the planner never subscribed");
        std::thread::sleep(Duration::from_millis(1));
    }
    let requests = bus
        .publisher::<PlanRequest>(Topic::PlanRequest)
        .expect("requests");

    requests.publish(&request(1, 1)).expect("request");
    let first = next_plan(&plans);
    assert_eq!(first.request_seq, 1);
    assert_eq!(first.status, Plan::SOLVED);
    // The same request again: the same plan, bit for bit, under the same
    // plan number.
    requests.publish(&request(1, 1)).expect("request again");
    let again = next_plan(&plans);
    assert!(
        granhop_bus::wire::same_message(&first, &again),
        "the copy got another plan: {first:?} then {again:?}"
    );
    // A new request is planned anew, numbered after the first plan: the copy
    // was answered, not planned.
    requests.publish(&request(2, 2)).expect("next request");
    let next = next_plan(&plans);
    assert_eq!((next.request_seq, next.seq), (2, first.seq + 1));
    assert_eq!(
        plans.try_receive().expect("bus"),
        None::<Plan>,
        "one plan each"
    );

    bus.request_termination();
    planner
        .join()
        .expect("planner thread")
        .expect("planner ends cleanly");
}

//! One conformance suite, written once over the `Transport` trait and run against
//! every implementation: ordering, blocking receive with timeout, fan-out.

use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::in_process::InProcess;
use granhop_bus::zenoh_bus::Zenoh;
use granhop_bus::zenoh_config::ZenohSettings;
use granhop_bus::{PlanRequest, Publish, Subscribe, Topic, Transport};
use std::time::Duration;

fn request(seq: u64) -> PlanRequest {
    PlanRequest {
        seq,
        sim_time_ns: seq * 10,
        impact_velocity_mps: -0.1 * seq as f64,
        body_height_m: 0.25,
        foot_height_m: 0.0,
        body_velocity_mps: -0.1 * seq as f64,
        foot_velocity_mps: -0.1 * seq as f64,
        surface_height_m: 0.0,
        hop_index: 0,
    }
}

fn delivers_in_order<T: Transport>(bus: &T) {
    let sub = bus
        .subscriber::<PlanRequest>(Topic::PlanRequest)
        .expect("subscriber");
    let publisher = bus
        .publisher::<PlanRequest>(Topic::PlanRequest)
        .expect("publisher");
    for seq in 0..10 {
        publisher.publish(&request(seq)).expect("publish");
    }
    for seq in 0..10 {
        let got = sub
            .receive_timeout(Duration::from_secs(5))
            .expect("receive");
        assert_eq!(got, Some(request(seq)));
    }
    assert_eq!(sub.try_receive().expect("receive"), None);
}

fn times_out_when_nothing_comes<T: Transport>(bus: &T) {
    let sub = bus
        .subscriber::<PlanRequest>(Topic::Plan)
        .expect("subscriber");
    let got: Option<PlanRequest> = sub
        .receive_timeout(Duration::from_millis(30))
        .expect("receive");
    assert_eq!(got, None);
}

fn fans_out_to_every_subscriber<T: Transport>(bus: &T) {
    let a = bus
        .subscriber::<PlanRequest>(Topic::State)
        .expect("subscriber a");
    let b = bus
        .subscriber::<PlanRequest>(Topic::State)
        .expect("subscriber b");
    assert!(
        bus.subscriber_count::<PlanRequest>(Topic::State)
            .expect("count")
            >= 2
    );
    let publisher = bus
        .publisher::<PlanRequest>(Topic::State)
        .expect("publisher");
    publisher.publish(&request(7)).expect("publish");
    for sub in [&a, &b] {
        assert_eq!(
            sub.receive_timeout(Duration::from_secs(5))
                .expect("receive"),
            Some(request(7))
        );
    }
}

/// `open_peer` builds the publishing side's bus inside the other thread, as a
/// second process would.
fn wakes_a_blocked_receiver_from_another_thread<T: Transport, P: Transport>(
    bus: &T,
    open_peer: impl FnOnce() -> P + Send + 'static,
) {
    let sub = bus
        .subscriber::<PlanRequest>(Topic::Command)
        .expect("subscriber");
    let (done, wait_done) = std::sync::mpsc::channel::<()>();
    let sender = std::thread::spawn(move || {
        let peer = open_peer();
        let publisher = peer
            .publisher::<PlanRequest>(Topic::Command)
            .expect("publisher");
        // As the sim does before tick 0: wait until the subscriber is seen.
        while peer
            .subscriber_count::<PlanRequest>(Topic::Command)
            .expect("count")
            < 1
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(20));
        publisher.publish(&request(3)).expect("publish");
        // A publisher that goes away takes its undelivered samples with it (iceoryx2):
        // stay until the receiver has read.
        let _ = wait_done.recv_timeout(Duration::from_secs(10));
    });
    let got = sub
        .receive_timeout(Duration::from_secs(10))
        .expect("receive");
    let _ = done.send(());
    assert_eq!(got, Some(request(3)));
    sender.join().expect("sender thread");
}

fn run_id(name: &str) -> String {
    format!("conformance-{name}-{}", std::process::id())
}

fn conforms<T: Transport, P: Transport>(bus: &T, open_peer: impl FnOnce() -> P + Send + 'static) {
    delivers_in_order(bus);
    times_out_when_nothing_comes(bus);
    fans_out_to_every_subscriber(bus);
    wakes_a_blocked_receiver_from_another_thread(bus, open_peer);
}

#[test]
fn in_process_conforms() {
    let bus = InProcess::default();
    let peer = bus.clone();
    conforms(&bus, move || peer);
}

#[test]
fn iceoryx2_conforms() {
    let id = run_id("ipc");
    let bus = Iceoryx::new(&id).expect("node");
    conforms(&bus, move || Iceoryx::new(&id).expect("peer node"));
}

/// A free TCP port on the loopback interface (bound, read, released).
fn free_port() -> u16 {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    listener.local_addr().expect("address").port()
}

#[test]
fn zenoh_conforms_between_two_peers_over_tcp() {
    let id = run_id("zenoh");
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let listening = ZenohSettings {
        listen: vec![endpoint.clone()],
        ..ZenohSettings::default()
    };
    let bus = Zenoh::open(&id, listening.to_config().expect("config")).expect("session");
    let connecting = ZenohSettings {
        connect: vec![endpoint],
        ..ZenohSettings::default()
    };
    conforms(&bus, move || {
        Zenoh::open(&id, connecting.to_config().expect("config")).expect("peer session")
    });
}

#[test]
fn zenoh_refuses_bytes_that_are_not_the_topic_type() {
    let id = run_id("zenoh-bytes");
    let bus =
        Zenoh::open(&id, ZenohSettings::default().to_config().expect("config")).expect("session");
    let requests = bus
        .subscriber::<PlanRequest>(Topic::PlanRequest)
        .expect("subscriber");
    // A plan on the request topic: a well-formed message of the wrong type.
    let plans = bus
        .publisher::<granhop_bus::Plan>(Topic::PlanRequest)
        .expect("publisher");
    plans
        .publish(&granhop_bus::Plan::zeroed())
        .expect("publish");
    let good = bus
        .publisher::<PlanRequest>(Topic::PlanRequest)
        .expect("publisher");
    good.publish(&request(1)).expect("publish");
    let got = requests
        .receive_timeout(Duration::from_secs(5))
        .expect("receive");
    assert_eq!(got, Some(request(1)));
    let rejects = requests.wire_rejects();
    assert_eq!((rejects.wrong_type, rejects.total()), (1, 1));
}

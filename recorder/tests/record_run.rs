//! The recorder process over the in-process bus, read back with `read_run`.

mod common;

use common::{publish_run, record_run, record_run_with_copies, wait_for_recorder, CONFIG_TEXT};
use granhop_bus::in_process::{InProcess, InProcessPublisher, InProcessSubscriber};
use granhop_bus::transport::BusMessage;
use granhop_bus::{run_status, BusError, FrameTransport, Schema, Topic, Transport};
use granhop_recorder::{process, read_run, StopReason, TopicCounts};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

#[test]
fn recorded_run_reads_back_exactly() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run.mcap");
    let (summary, published) = record_run(200, &out);

    assert_eq!(
        summary.stop,
        StopReason::RunEnded {
            run_status: run_status::FINISHED,
            failure: 0
        }
    );
    assert_eq!(
        summary.counts,
        TopicCounts {
            state: 201,
            command: 200,
            plan_request: 1,
            plan: 1
        }
    );
    assert_eq!(summary.path, out);

    let record = read_run(&out).expect("reads");
    assert!(record.complete);
    assert_eq!(record.states, published.states);
    assert_eq!(record.commands, published.commands);
    assert_eq!(record.plan_requests, published.plan_requests);
    assert_eq!(record.plans, published.plans);
    assert_eq!(record.metadata["config"], CONFIG_TEXT);
    assert_eq!(record.metadata["seed"], "42");
    assert_eq!(record.metadata["run_id"], "test-run");
    assert_eq!(record.metadata["version"], env!("CARGO_PKG_VERSION"));
}

#[test]
fn resent_states_and_their_repeated_answers_are_written_once() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run.mcap");
    let (summary, published) = record_run_with_copies(50, &out, 3);
    assert_eq!((summary.counts.state, summary.counts.command), (51, 50));
    let record = read_run(&out).expect("reads");
    assert_eq!(record.states, published.states);
    assert_eq!(record.commands, published.commands);
}

#[test]
fn file_uses_sim_time_json_and_json_schemas() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run.mcap");
    record_run(20, &out);
    let bytes = std::fs::read(&out).expect("file");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("has summary");
    assert!(!summary.chunk_indexes.is_empty());
    assert!(summary
        .chunk_indexes
        .iter()
        .all(|c| c.compression == "zstd"));
    let mut topics: Vec<_> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    assert_eq!(
        topics,
        ["/com", "/command", "/plan", "/plan_request", "/state"]
    );
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("message");
        let channel = &message.channel;
        assert_eq!(channel.message_encoding, "json");
        let schema = channel.schema.as_ref().expect("schema");
        assert_eq!(schema.encoding, "jsonschema");
        let json: serde_json::Value = serde_json::from_slice(&message.data).expect("json");
        let sim_time = json["sim_time_ns"].as_u64().expect("sim time");
        assert_eq!(message.log_time, sim_time);
        assert_eq!(message.publish_time, sim_time);
        let expected_schema: serde_json::Value =
            serde_json::from_slice(&schema.data).expect("schema json");
        let expected_name = match channel.topic.as_str() {
            "/state" => granhop_bus::RobotState::TYPE_NAME,
            "/command" => granhop_bus::MotorCommand::TYPE_NAME,
            "/plan_request" => granhop_bus::PlanRequest::TYPE_NAME,
            "/plan" => granhop_bus::Plan::TYPE_NAME,
            // Derived from each state (not a bus topic: no service).
            "/com" => {
                assert!(json["com_height_m"].is_f64(), "{json}");
                granhop_recorder::com::COM_TYPE
            }
            other => panic!("unexpected topic {other}"),
        };
        assert_eq!(schema.name, expected_name);
        assert_eq!(expected_schema["title"], expected_name);
        if channel.topic != "/com" {
            assert_eq!(
                channel.metadata["service"],
                format!("granhop/test-run{}", channel.topic)
            );
        }
    }
}

/// The in-process bus with a stop flag standing in for SIGTERM.
#[derive(Clone, Default)]
struct Stoppable {
    bus: InProcess,
    stop: Arc<AtomicBool>,
}

impl Transport for Stoppable {
    type Publisher<M: BusMessage> = InProcessPublisher;
    type Subscriber<M: BusMessage> = InProcessSubscriber;

    fn publisher<M: BusMessage>(&self, topic: Topic) -> Result<InProcessPublisher, BusError> {
        self.bus.publisher::<M>(topic)
    }
    fn subscriber<M: BusMessage>(&self, topic: Topic) -> Result<InProcessSubscriber, BusError> {
        self.bus.subscriber::<M>(topic)
    }
    fn subscriber_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        self.bus.subscriber_count::<M>(topic)
    }
    fn publisher_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        self.bus.publisher_count::<M>(topic)
    }
    fn termination_requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
}

impl FrameTransport for Stoppable {
    type FramePublisher = <InProcess as FrameTransport>::FramePublisher;
    type FrameSubscriber = <InProcess as FrameTransport>::FrameSubscriber;

    fn frame_publisher(&self, max_spheres: usize) -> Result<Self::FramePublisher, BusError> {
        self.bus.frame_publisher(max_spheres)
    }
    fn frame_subscriber(&self) -> Result<Self::FrameSubscriber, BusError> {
        self.bus.frame_subscriber()
    }
    fn frame_subscriber_count(&self) -> Result<usize, BusError> {
        self.bus.frame_subscriber_count()
    }
}

#[test]
fn termination_drains_and_finishes_the_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run.mcap");
    let bus = Stoppable::default();
    let publisher_bus = bus.clone();
    let publisher = std::thread::spawn(move || {
        wait_for_recorder(&publisher_bus);
        // Every state stays RUNNING: only the stop request ends the recording.
        let published = publish_run(&publisher_bus, 50, run_status::RUNNING, 1);
        publisher_bus.stop.store(true, Ordering::SeqCst);
        published
    });
    let summary = process::run(&bus, &common::config(), CONFIG_TEXT, "test-run", &out, None)
        .expect("records");
    let published = publisher.join().expect("publisher");
    assert_eq!(summary.stop, StopReason::Terminated);
    assert_eq!(summary.counts.state, 51);
    let record = read_run(&out).expect("reads");
    assert!(record.complete);
    assert_eq!(record.states, published.states);
    assert_eq!(record.commands, published.commands);
    assert_eq!(record.plans, published.plans);
}

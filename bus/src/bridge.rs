//! Forwarding one topic from one bus to another (the `granhop bridge`
//! process runs one of these per topic and direction). A forwarder opens its
//! ports only once the source has a publisher and the destination a
//! subscriber, so that remote peers appear to local processes as local ones
//! would: the sim, which waits for a command publisher and state subscribers,
//! does not start before the remote controller is there.

use crate::transport::{BusError, BusMessage, Publish, Subscribe, Transport};
use crate::wire::WireRejects;
use crate::Topic;
use std::time::Duration;

/// How long a forwarder blocks before it checks for a stop request.
const POLL: Duration = Duration::from_millis(20);

/// What one forwarder did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Forwarded {
    /// Messages forwarded.
    pub messages: u64,
    /// Received bytes refused as not a message of the topic (never forwarded).
    pub rejects: WireRejects,
}

/// Forwards `topic` (messages of type `M`) from `source` to `destination` until
/// `stop()` is true; `on_progress` sees the running counts after each message.
pub fn forward<M: BusMessage, S: Transport, D: Transport>(
    topic: Topic,
    source: &S,
    destination: &D,
    stop: &dyn Fn() -> bool,
    on_progress: &mut dyn FnMut(Forwarded),
) -> Result<Forwarded, BusError> {
    let mut done = Forwarded::default();
    while source.publisher_count::<M>(topic)? == 0 || destination.subscriber_count::<M>(topic)? == 0
    {
        if stop() {
            return Ok(done);
        }
        std::thread::sleep(POLL);
    }
    // Subscribed first: once the destination sees this publisher (and the sim
    // starts), nothing sent on the source is missed.
    let subscriber = source.subscriber::<M>(topic)?;
    let publisher = destination.publisher::<M>(topic)?;
    while !stop() {
        match subscriber.receive_timeout(POLL)? {
            Some(message) => {
                publisher.publish(&message)?;
                done.messages += 1;
                done.rejects = subscriber.wire_rejects();
                on_progress(done);
            }
            None => {
                publisher.refresh()?;
                let rejects = subscriber.wire_rejects();
                if rejects != done.rejects {
                    done.rejects = rejects;
                    on_progress(done);
                }
            }
        }
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::in_process::InProcess;
    use crate::PlanRequest;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;

    #[test]
    fn forwards_in_order_once_the_destination_listens() {
        let (source, destination) = (InProcess::default(), InProcess::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (s, d, st) = (source.clone(), destination.clone(), stop.clone());
        let forwarder = std::thread::spawn(move || {
            forward::<PlanRequest, _, _>(
                Topic::PlanRequest,
                &s,
                &d,
                &|| st.load(Ordering::SeqCst),
                &mut |_| {},
            )
        });
        let listener = destination
            .subscriber::<PlanRequest>(Topic::PlanRequest)
            .expect("subscriber");
        let publisher = source
            .publisher::<PlanRequest>(Topic::PlanRequest)
            .expect("publisher");
        // The forwarder subscribes on the source once it sees both ends.
        while source
            .subscriber_count::<PlanRequest>(Topic::PlanRequest)
            .expect("count")
            == 0
        {
            std::thread::sleep(Duration::from_millis(2));
        }
        for seq in 0..5 {
            let request = PlanRequest {
                seq,
                sim_time_ns: seq,
                impact_velocity_mps: -0.5,
                body_height_m: 0.25,
                foot_height_m: 0.0,
                body_velocity_mps: -0.5,
                foot_velocity_mps: -0.5,
                surface_height_m: 0.0,
                hop_index: 0,
            };
            publisher.publish(&request).expect("publish");
        }
        for seq in 0..5 {
            let got: PlanRequest = listener
                .receive_timeout(Duration::from_secs(5))
                .expect("receive")
                .expect("forwarded");
            assert_eq!(got.seq, seq);
        }
        stop.store(true, Ordering::SeqCst);
        let done = forwarder.join().expect("thread").expect("forwarded");
        assert_eq!(done.messages, 5);
    }
}

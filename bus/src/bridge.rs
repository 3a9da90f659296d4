//! Forwarding one topic from one bus to another (the `granhop bridge`
//! process runs one of these per topic and direction). A forwarder subscribes
//! on its source only once its destination has a subscriber, so that a remote
//! peer appears to the local processes as a local subscriber would: the sim
//! does not start before the remote controller listens.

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
    let publisher = destination.publisher::<M>(topic)?;
    let mut done = Forwarded::default();
    while destination.subscriber_count::<M>(topic)? == 0 {
        if stop() {
            return Ok(done);
        }
        std::thread::sleep(POLL);
    }
    let subscriber = source.subscriber::<M>(topic)?;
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
        // The forwarder subscribes on the source once it sees the listener.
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

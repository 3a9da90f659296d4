//! The planner process: answers each plan request with a plan, warm-starting
//! the solver from the previous answer (the hops of a run are alike).

use crate::formulation::Decision;
use crate::plan::{plan_from, request_start};
use crate::solve::PlanStatus;
use granhop_bus::{Plan, PlanRequest, Publish, Subscribe, Topic, Transport};
use granhop_config::RunConfig;
use std::time::Duration;

/// Largest height or speed a request may carry, m or m/s: beyond it the state
/// is not a hopping robot's.
const LARGEST_REQUEST_VALUE: f64 = 100.0;

/// Why a request is refused, if it is.
pub fn refusal(request: &PlanRequest) -> Option<&'static str> {
    let v0 = request.impact_velocity_mps;
    if !(v0.is_finite() && v0 <= 0.0) {
        return Some("impact velocity must be finite and <= 0");
    }
    let state = [
        request.body_height_m,
        request.foot_height_m,
        request.body_velocity_mps,
        request.foot_velocity_mps,
        request.surface_height_m,
    ];
    if !state
        .iter()
        .all(|v| v.is_finite() && v.abs() <= LARGEST_REQUEST_VALUE)
    {
        return Some("start state must be finite and within 100 m, m/s");
    }
    if request.body_height_m <= request.foot_height_m {
        return Some("the body must be above the foot");
    }
    None
}

/// Serves plan requests until asked to stop.
pub fn run<T: Transport>(bus: &T, cfg: &RunConfig) -> anyhow::Result<()> {
    let requests = bus.subscriber::<PlanRequest>(Topic::PlanRequest)?;
    let plans = bus.publisher::<Plan>(Topic::Plan)?;
    let mut seq = 0;
    // The request answered last and its answer.
    let mut answered: Option<(PlanRequest, Plan)> = None;
    let mut previous: Option<Decision> = None;
    while !bus.termination_requested() {
        let Some(request) = requests.receive_timeout(Duration::from_millis(50))? else {
            plans.refresh()?;
            continue;
        };
        // The same request again (a network transport hands its last request
        // to late subscribers again; a lockstep controller sends it again while
        // its plan is awaited, the plan or the request maybe lost on a link that
        // went down): its answer is sent again, not worked out again.
        if let Some((_, plan)) = answered.filter(|(last, _)| *last == request) {
            tracing::debug!(
                seq = request.seq,
                "request already answered: its plan sent again"
            );
            plans.publish(&plan)?;
            continue;
        }
        let plan = if let Some(reason) = refusal(&request) {
            tracing::warn!(seq = request.seq, reason, "plan request refused");
            let mut refused = Plan::zeroed();
            refused.seq = seq;
            refused.request_seq = request.seq;
            refused.sim_time_ns = request.sim_time_ns;
            refused.status = Plan::REFUSED;
            refused
        } else {
            let v0 = request.impact_velocity_mps;
            let started = std::time::Instant::now();
            let planned = plan_from(cfg, v0, request_start(&request), previous.as_ref())?;
            let s = &planned.solution;
            if s.status == PlanStatus::Solved {
                previous = Some(s.decision);
            }
            tracing::info!(
                v0,
                hop = request.hop_index,
                status = ?s.status,
                cost = s.cost_n2_s,
                violation = s.max_violation,
                millis = started.elapsed().as_secs_f64() * 1e3,
                "planned"
            );
            planned.to_message(seq, request.seq, request.sim_time_ns)
        };
        plans.publish(&plan)?;
        answered = Some((request, plan));
        seq += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use granhop_bus::in_process::InProcess;
    use granhop_bus::wire::same_message;

    fn request() -> PlanRequest {
        PlanRequest {
            seq: 1,
            sim_time_ns: 0,
            impact_velocity_mps: -0.2,
            body_height_m: 0.25,
            foot_height_m: 0.0,
            body_velocity_mps: -0.2,
            foot_velocity_mps: -0.2,
            surface_height_m: 0.0,
            hop_index: 1,
        }
    }

    #[test]
    fn untrusted_requests_are_refused_with_a_reason() {
        assert_eq!(refusal(&request()), None);
        let cases = [
            PlanRequest {
                impact_velocity_mps: 0.5,
                ..request()
            },
            PlanRequest {
                foot_velocity_mps: f64::NAN,
                ..request()
            },
            PlanRequest {
                surface_height_m: 1e6,
                ..request()
            },
            PlanRequest {
                body_height_m: -0.1,
                ..request()
            },
        ];
        for case in cases {
            assert!(refusal(&case).is_some(), "{case:?}");
        }
    }

    /// The next plan on `plans`.
    fn next_plan(plans: &impl Subscribe<Plan>) -> Plan {
        plans
            .receive_timeout(Duration::from_secs(30))
            .expect("bus")
            .expect("a plan")
    }

    /// The planner process over the in-process bus: a copy of the request it
    /// answered last (sent again by a lockstep controller whose plan may have
    /// been lost on a link that went down) gets the same plan again, not a
    /// new one.
    #[test]
    fn a_copy_of_the_request_answered_last_gets_the_same_plan_again() {
        let bus = InProcess::default();
        let plans = bus.subscriber::<Plan>(Topic::Plan).expect("plans");
        let planner_bus = bus.clone();
        let planner = std::thread::spawn(move || run(&planner_bus, &RunConfig::default()));
        assert!(
            bus.await_subscriber(Topic::PlanRequest, Duration::from_secs(10)),
            "the planner never subscribed"
        );
        let requests = bus
            .publisher::<PlanRequest>(Topic::PlanRequest)
            .expect("requests");

        requests.publish(&request()).expect("request");
        let first = next_plan(&plans);
        assert_eq!(first.request_seq, 1);
        assert_eq!(first.status, Plan::SOLVED);
        // The same request again: the same plan, bit for bit, under the same
        // plan number.
        requests.publish(&request()).expect("request again");
        let again = next_plan(&plans);
        assert!(
            same_message(&first, &again),
            "the copy got another plan: {first:?} then {again:?}"
        );
        // A new request is planned anew, numbered after the first plan: the
        // copy was answered, not planned.
        let second = PlanRequest {
            seq: 2,
            sim_time_ns: 2_000_000,
            hop_index: 2,
            ..request()
        };
        requests.publish(&second).expect("next request");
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
}

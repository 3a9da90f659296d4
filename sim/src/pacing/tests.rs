//! The clock modes' decisions on a clock that moves only when told to.

use super::*;
use crate::clock::ManualClock;
use crate::hop_world::HopWorld;
use crate::world::RftWorld;
use granhop_bus::control_phase;

fn config() -> RunConfig {
    granhop_config::load_defaults(&[]).expect("defaults")
}

/// The state of tick `seq` (1 kHz: `seq` ms of sim time).
fn state(cfg: &RunConfig, seq: u64) -> RobotState {
    let world = RftWorld::new(cfg).expect("world");
    RobotState {
        seq,
        sim_time_ns: seq * 1_000_000,
        ..world.robot_state()
    }
}

/// The controller's answer to the state of tick `seq`.
fn answer(seq: u64) -> MotorCommand {
    MotorCommand {
        force_n: 1.0,
        feedforward_n: 1.0,
        control_phase: control_phase::STANCE,
        ..MotorCommand::waiting(seq, seq * 1_000_000)
    }
}

/// Real-time pacing on `clock` whose tick 0 has had its answer (the clock
/// started), and its gate.
fn started<'c>(
    cfg: &RunConfig,
    clock: &'c ManualClock,
) -> (RealTime<'c, ManualClock>, CommandGate) {
    let mut pacing = RealTime::new(cfg, clock);
    let mut gate = CommandGate::new(cfg.robot.motor_force_limit_n);
    assert_eq!(pacing.start_tick(0), None);
    assert!(pacing.offer(&mut gate, answer(0), &state(cfg, 0)));
    pacing.take(0);
    (pacing, gate)
}

const MS: Duration = Duration::from_millis(1);

#[test]
fn real_time_ticks_follow_the_clock_from_the_first_command() {
    let cfg = config();
    let clock = ManualClock::new();
    let mut pacing = RealTime::new(&cfg, &clock);
    let mut gate = CommandGate::new(cfg.robot.motor_force_limit_n);
    assert_eq!(pacing.start_tick(0), None);
    // Tick 0 waits for the controller up to the start-up timeout ...
    let armed = clock.now();
    assert_eq!(pacing.deadline(0), armed + Duration::from_secs(20));
    // ... which answers 3 s later: the clock starts then.
    clock.advance(Duration::from_secs(3));
    assert!(pacing.offer(&mut gate, answer(0), &state(&cfg, 0)));
    let tick = pacing.take(0);
    assert_eq!((tick.apply, tick.fresh), (Some(answer(0)), true));
    let started = clock.now();
    assert_eq!(pacing.start_tick(1), None);
    assert_eq!(
        clock.now(),
        started + MS,
        "tick 1 starts one period after tick 0's answer"
    );
    assert_eq!(pacing.deadline(1), started + 2 * MS);
}

#[test]
fn a_late_command_is_held_and_counted_but_is_not_fresh() {
    let cfg = config();
    let clock = ManualClock::new();
    let (mut pacing, mut gate) = started(&cfg, &clock);
    for seq in 1..=2 {
        assert_eq!(pacing.start_tick(seq), None);
        let tick = pacing.take(seq);
        assert_eq!((tick.apply, tick.fresh), (Some(answer(0)), false), "held");
    }
    assert_eq!(pacing.start_tick(3), None);
    // Tick 2's answer comes during tick 3: applied, late; tick 0's again is stale.
    assert!(!pacing.offer(&mut gate, answer(2), &state(&cfg, 3)));
    assert!(!pacing.offer(&mut gate, answer(0), &state(&cfg, 3)));
    let tick = pacing.take(3);
    assert_eq!((tick.apply, tick.fresh), (Some(answer(2)), false));
    assert_eq!(pacing.late_commands, 1);
    assert_eq!(gate.counts().stale, 1);
}

#[test]
fn a_sim_that_falls_max_missed_ticks_behind_fails_as_sim_behind_and_overruns_are_counted() {
    let cfg = config();
    let clock = ManualClock::new();
    let (mut pacing, _) = started(&cfg, &clock);
    assert_eq!(pacing.start_tick(1), None);
    pacing.take(1);
    // Tick 1's step takes 3 periods: an overrun, and tick 2 starts 2 late.
    clock.advance(3 * MS);
    pacing.end_tick(1);
    assert_eq!(pacing.overruns, 1);
    assert_eq!(pacing.start_tick(2), None);
    // Then a step of 5 periods: tick 3 starts 4 (`max_missed_ticks`) late.
    pacing.take(2);
    clock.advance(5 * MS);
    pacing.end_tick(2);
    assert_eq!(cfg.timing.max_missed_ticks, 4);
    assert_eq!(pacing.start_tick(3), Some(failure::SIM_BEHIND));
}

#[test]
fn lockstep_waits_for_this_ticks_answer_until_its_deadline() {
    let cfg = config();
    let clock = ManualClock::new();
    let mut pacing = Lockstep::new(&cfg, &clock);
    assert_eq!(pacing.start_tick(0), None, "a lockstep tick starts at once");
    let now = clock.now();
    let deadlines = [pacing.deadline(0), pacing.deadline(1)];
    assert_eq!(deadlines, [now + Duration::from_secs(20), now + 250 * MS]);
    assert_eq!(
        pacing.resend_after(),
        Some(Duration::from_secs_f64(cfg.timing.state_resend_s))
    );
    let mut gate = CommandGate::new(cfg.robot.motor_force_limit_n);
    let s = state(&cfg, 5);
    assert!(
        !pacing.offer(&mut gate, answer(4), &s),
        "an earlier tick's answer"
    );
    assert!(pacing.offer(&mut gate, answer(5), &s));
    assert_eq!(gate.counts().stale, 1);
    let tick = pacing.take(5);
    assert_eq!((tick.apply, tick.fresh), (Some(answer(5)), true));
    // No answer: the fallback.
    let tick = pacing.take(6);
    assert_eq!((tick.apply, tick.fresh), (None, false));
    let nan = MotorCommand {
        force_n: f64::NAN,
        ..answer(7)
    };
    assert!(!pacing.offer(&mut gate, nan, &state(&cfg, 7)));
    assert_eq!(gate.counts().non_finite, 1);
}
